"""Cyclic queries in grounding: sparse KBs where arc consistency alone keeps wrong answers.

Filtering the variables' domains by semi-joins (arc consistency) answers tree-shaped
queries exactly; a query whose atoms form a cycle (two atoms on one pair of variables, or
a triangle) also needs the backtracking check. Random dense KBs hide a missing check
(filtering alone happens to give the answer), so these KBs plant a "crossing" where every
pairwise check passes and no joint assignment exists, amid sparse noise (issue 15).
"""

from __future__ import annotations

import itertools
import random

import pytest

from pipeline.grounding import ground
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import parse_lf

_AXES = ((Relation.LEFT, Relation.RIGHT), (Relation.FRONT, Relation.BEHIND),
         (Relation.ABOVE, Relation.BELOW))


def _axis(rel: Relation) -> int:
    return next(i for i, pair in enumerate(_AXES) if rel in pair)


def _kb(n: int, planted: list[tuple[Relation, int, int]], rng: random.Random,
        noise: float) -> KnowledgeBase:
    """``planted`` relations plus, on each axis of each other pair, one random relation
    with probability ``noise`` (never contradicting a planted one)."""
    relations: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    taken = set()
    for rel, x, y in planted:
        relations[rel].append((x, y))
        taken.add((frozenset((x, y)), _axis(rel)))
    for x, y in itertools.combinations(range(1, n + 1), 2):
        for i, (pos, neg) in enumerate(_AXES):
            if (frozenset((x, y)), i) not in taken and rng.random() < noise:
                relations[pos if rng.random() < 0.5 else neg].append((x, y))
    objects = [KBObject(i, f"o{i}", ("thing",)) for i in range(1, n + 1)]
    return KnowledgeBase.create(objects, relations)


def _holds(kb: KnowledgeBase, rel: Relation, x: int, y: int) -> bool:
    return y in kb.related(x, rel)


def test_the_hand_made_crossing_grounds_to_nothing() -> None:
    # x left of y and x behind y for one y: 1 and 4 each have both, but to different objects
    kb = KnowledgeBase.create([KBObject(i, f"o{i}", ("thing",)) for i in range(1, 5)],
                              {Relation.LEFT: [(1, 2), (4, 3)],
                               Relation.BEHIND: [(1, 3), (4, 2)]})
    lf = parse_lf("lambda x. exists y. left_rel(x, y) & behind_rel(x, y)")
    assert ground(lf, kb) == frozenset()
    # one more fact makes 1 an answer, and only 1
    kb2 = KnowledgeBase.create(list(kb.objects), {Relation.LEFT: [(1, 2), (4, 3), (1, 3)],
                                                  Relation.BEHIND: [(1, 3), (4, 2)]})
    assert ground(lf, kb2) == frozenset({1})


def test_the_hand_made_triangle_grounds_to_nothing() -> None:
    # 1 -left-> 2 -front-> 3 and 1 -above-> 6; 4 -left-> 5 -front-> 6 and 4 -above-> 3
    kb = KnowledgeBase.create([KBObject(i, f"o{i}", ("thing",)) for i in range(1, 7)],
                              {Relation.LEFT: [(1, 2), (4, 5)],
                               Relation.FRONT: [(2, 3), (5, 6)],
                               Relation.ABOVE: [(1, 6), (4, 3)]})
    lf = parse_lf("lambda x. exists y. exists z. left_rel(x, y) & front_rel(y, z)"
                  " & above_rel(x, z)")
    assert ground(lf, kb) == frozenset()


@pytest.mark.parametrize("shape", ["pair", "triangle"])
def test_sparse_kbs_with_a_planted_crossing_match_a_brute_force_evaluation(shape: str) -> None:
    rng = random.Random(f"cycles-{shape}")
    filtering_not_enough = 0
    for _ in range(60):
        n = rng.randint(6, 9)
        a, b, c = rng.sample([Relation.LEFT, Relation.FRONT, Relation.ABOVE], 3)
        a, b, c = (rng.choice(_AXES[_axis(r)]) for r in (a, b, c))
        ids = rng.sample(range(1, n + 1), 6)
        if shape == "pair":
            x1, x2, y1, y2 = ids[:4]
            planted = [(a, x1, y1), (b, x1, y2), (a, x2, y2), (b, x2, y1)]
            lf = parse_lf(f"lambda x. exists y. {a.value}_rel(x, y) & {b.value}_rel(x, y)")
        else:
            x1, y1, z1, x2, y2, z2 = ids
            planted = [(a, x1, y1), (b, y1, z1), (c, x1, z2),
                       (a, x2, y2), (b, y2, z2), (c, x2, z1)]
            lf = parse_lf(f"lambda x. exists y. exists z. {a.value}_rel(x, y) & "
                          f"{b.value}_rel(y, z) & {c.value}_rel(x, z)")
        kb = _kb(n, planted, rng, noise=0.15)
        everyone = range(1, n + 1)
        if shape == "pair":
            want = {x for x in everyone for y in everyone
                    if _holds(kb, a, x, y) and _holds(kb, b, x, y)}
        else:
            want = {x for x in everyone for y in everyone for z in everyone
                    if _holds(kb, a, x, y) and _holds(kb, b, y, z) and _holds(kb, c, x, z)}
        assert ground(lf, kb) == want, (lf, kb)
        # x1 and x2 pass every pairwise check by construction: when one is not an answer,
        # filtering alone would have kept it
        filtering_not_enough += not {x1, x2} <= want
    assert filtering_not_enough >= 30
