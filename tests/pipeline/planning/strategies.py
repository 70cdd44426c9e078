"""Hypothesis strategies for planning scenes: random blocking DAGs and their targets."""

from __future__ import annotations

from hypothesis import strategies as st

from pipeline.kb import KnowledgeBase
from tests.pipeline.planning.synthetic import kb_from_blocks


@st.composite
def blocking_dags(draw: st.DrawFn, min_n: int = 3, max_n: int = 40,
                  ) -> tuple[KnowledgeBase, int]:
    """A KB whose blocking relation is a random DAG, and a target drawn from it.

    Ids are arbitrary distinct integers (not ``1..n``). The objects are put in the order
    drawn; object ``i`` may be blocked by any of the ``reach`` objects after it (each edge
    drawn with probability ``density``, as a stacking or a front/behind relation), so
    chains, wide fans and diamonds all come out. The target is drawn with a bias to the
    start of the order, where the transitive blockers are many.
    """
    n = draw(st.integers(min_n, max_n))
    ids = draw(st.lists(st.integers(0, 10_000), min_size=n, max_size=n, unique=True))
    reach = draw(st.integers(1, n - 1)) if n > 1 else 1
    density = draw(st.integers(5, 100))
    in_front: list[tuple[int, int]] = []
    on_top: list[tuple[int, int]] = []
    for i in range(n):
        for j in range(i + 1, min(n, i + 1 + reach)):
            if draw(st.integers(0, 99)) < density:
                (on_top if draw(st.booleans()) else in_front).append((ids[j], ids[i]))
    kb = kb_from_blocks(ids, in_front, on_top)
    target = ids[draw(st.integers(0, n - 1) | st.integers(0, min(n - 1, 2)))]
    return kb, target
