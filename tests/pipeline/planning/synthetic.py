"""Synthetic planning scenes for tests and benchmarks (seeded, deterministic).

A test fixture, not part of the shipped package: the tests import it as
``tests.pipeline.planning.synthetic`` and ``benchmarks/planning.py`` the same way (the
benchmarks put the repository root on ``sys.path``).

- :func:`wide_scene`: the target directly behind every other object (``k = n - 1``
  blockers, all independent): the case where relevance pruning and the lower bound
  matter most.
- :func:`random_scene`: a random blocking DAG. Objects are put in a random order; each
  one is blocked by a few objects later in that order, each blocker standing in front of
  it (``behind``) or on it (``above``). The target is the object with the most transitive
  blockers (lowest id on ties).
- :func:`kb_from_blocks`: a KB from explicit "y blocks x" edges.

Objects carry no geometry; names and categories are plain labels.
"""

from __future__ import annotations

import random
from collections.abc import Iterable
from dataclasses import dataclass

from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.planning.blockers import BlockingGraph

__all__ = ["Scene", "kb_from_blocks", "random_scene", "wide_scene"]


@dataclass(frozen=True, slots=True)
class Scene:
    """A knowledge base and the object to fetch from it."""

    kb: KnowledgeBase
    target: int
    family: str = "custom"


def kb_from_blocks(ids: Iterable[int], in_front: Iterable[tuple[int, int]] = (),
                   on_top: Iterable[tuple[int, int]] = ()) -> KnowledgeBase:
    """A KB where ``(y, x)`` in ``in_front`` puts ``y`` in front of ``x`` and ``(y, x)`` in
    ``on_top`` stands ``y`` on ``x``: in both, ``y`` blocks ``x``."""
    objects = [KBObject(i, f"object {i}", ("object",)) for i in ids]
    relations = {
        Relation.BEHIND: [(x, y) for y, x in in_front],
        Relation.ABOVE: [(y, x) for y, x in on_top],
    }
    return KnowledgeBase.create(objects, relations)


def wide_scene(n: int) -> Scene:
    """Object 1 is the target, directly behind objects ``2..n``."""
    if n < 1:
        raise ValueError(f"a scene needs at least one object, not {n}")
    ids = range(1, n + 1)
    return Scene(kb_from_blocks(ids, in_front=[(y, 1) for y in ids if y != 1]), 1, "wide")


def random_scene(seed: int, n: int, degree: float = 1.5, stack_share: float = 0.25,
                 reach: int = 8) -> Scene:
    """A random blocking DAG on ids ``1..n`` (arguments in the order of
    ``sim.generate.random_scene(seed, n_objects)``).

    Each object is blocked by about ``degree`` of the ``reach`` objects that follow it in
    a random order (so the blocking chains stay local, as on a real table);
    ``stack_share`` of the blocking edges are stackings, the rest front/behind.
    """
    if n < 1:
        raise ValueError(f"a scene needs at least one object, not {n}")
    rng = random.Random(seed)
    order = list(range(1, n + 1))
    rng.shuffle(order)
    in_front: list[tuple[int, int]] = []
    on_top: list[tuple[int, int]] = []
    p = min(1.0, degree / max(1, reach))
    for i, x in enumerate(order):
        for y in order[i + 1: i + 1 + reach]:
            if rng.random() < p:
                (on_top if rng.random() < stack_share else in_front).append((y, x))
    kb = kb_from_blocks(range(1, n + 1), in_front, on_top)
    graph = BlockingGraph.from_kb(kb)
    target = max(kb.ids, key=lambda i: (len(graph.relevant(i)), -i))
    return Scene(kb, target, "random")
