"""Spatial relations (gated Eq. 2) and the KB they build."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.errors import PipelineError
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.perception.relations import (
    Box,
    RelationError,
    build_kb,
    relation_between,
    spatial_relations,
)


def _table1_objects() -> list[KBObject]:
    from sim import load_scene

    scene = load_scene("table1")
    return [KBObject(r.id, r.name, r.spec.categories, r.position, r.aabb_size())
            for r in scene.resolved_objects()]


def _reference(boxes: list[Box], margin: float = 0.0, min_offset: float = 0.0,
               gated: bool = True) -> dict[Relation, set[tuple[int, int]]]:
    """A direct, pair-by-pair transcription of the gated Eq. 2."""
    out: dict[Relation, set[tuple[int, int]]] = {r: set() for r in Relation}
    for a, b in itertools.permutations(boxes, 2):
        ov = [min(a.center[k] + a.size[k] / 2, b.center[k] + b.size[k] / 2)
              - max(a.center[k] - a.size[k] / 2, b.center[k] - b.size[k] / 2) > margin
              for k in range(3)]
        dx, dy, dz = (a.center[k] - b.center[k] for k in range(3))
        diff = {Relation.FRONT: -dx, Relation.BEHIND: dx, Relation.LEFT: dy,
                Relation.RIGHT: -dy, Relation.BELOW: -dz, Relation.ABOVE: dz}
        allowed = {Relation.FRONT: ov[1], Relation.BEHIND: ov[1], Relation.LEFT: ov[0],
                   Relation.RIGHT: ov[0], Relation.ABOVE: ov[0] and ov[1],
                   Relation.BELOW: ov[0] and ov[1]}
        cands = [(diff[r], r) for r in Relation if allowed[r] or not gated]
        if not cands:
            continue
        score, rel = max(cands, key=lambda c: c[0])
        if score > min_offset:
            out[rel].add((a.id, b.id))
    return out


def test_table1_ground_truth_gives_table1(table1_kb: KnowledgeBase) -> None:
    kb = build_kb(_table1_objects())
    assert {r: kb.pairs(r) for r in Relation} == {r: table1_kb.pairs(r) for r in Relation}
    assert [(o.id, o.name, o.categories) for o in kb.objects] == [
        (o.id, o.name, o.categories) for o in table1_kb.objects]
    assert all(o.position is not None and o.size is not None for o in kb.objects)


def test_plain_eq2_does_not_give_table1(table1_kb: KnowledgeBase) -> None:
    kb = build_kb(_table1_objects(), gated=False)
    assert 8 in kb.related(1, Relation.LEFT)  # a diagonal pair: what the gating removes
    assert kb.pairs(Relation.LEFT) != table1_kb.pairs(Relation.LEFT)


def test_stack_gives_above_and_below() -> None:
    bottom = Box(1, (0.8, 0.0, 0.80), (0.08, 0.08, 0.10))
    top = Box(2, (0.805, 0.01, 0.91), (0.07, 0.07, 0.12))
    rel = spatial_relations([bottom, top])
    assert rel[Relation.ABOVE] == {(2, 1)} and rel[Relation.BELOW] == {(1, 2)}
    assert relation_between(top, bottom) is Relation.ABOVE


def test_rows_and_gating() -> None:
    near_left = Box(1, (0.6, 0.2, 0.8), (0.08, 0.08, 0.1))
    near_right = Box(2, (0.6, -0.2, 0.8), (0.08, 0.08, 0.1))
    far_left = Box(3, (0.8, 0.23, 0.8), (0.08, 0.08, 0.1))
    rel = spatial_relations([near_left, near_right, far_left])
    assert (1, 2) in rel[Relation.LEFT]
    assert (1, 3) in rel[Relation.FRONT] and (3, 1) in rel[Relation.BEHIND]
    # diagonal: no overlap on either axis, no relation at all
    assert relation_between(far_left, near_right) is None
    assert relation_between(far_left, near_right, gated=False) is Relation.LEFT


def test_overlap_margin_and_min_offset() -> None:
    a = Box(1, (0.60, 0.0, 0.8), (0.10, 0.08, 0.1))
    b = Box(2, (0.695, 0.3, 0.8), (0.10, 0.08, 0.1))  # 5 mm overlap in depth
    assert relation_between(a, b) is Relation.RIGHT
    assert relation_between(a, b, overlap_margin=0.01) is None
    gap = Box(3, (0.712, 0.3, 0.8), (0.10, 0.08, 0.1))  # 12 mm gap in depth
    assert relation_between(a, gap) is None
    assert relation_between(a, gap, overlap_margin=-0.02) is Relation.RIGHT
    assert relation_between(a, b, min_offset=0.5) is None


def test_matches_a_pairwise_reference_in_blocks() -> None:
    rng = np.random.default_rng(7)
    boxes = [Box(int(i), tuple(rng.uniform(0, 1, 3)), tuple(rng.uniform(0.05, 0.4, 3)))
             for i in rng.permutation(200)[:60] + 1]
    for margin, block in ((0.0, 7), (0.02, 256), (-0.03, 1)):
        got = spatial_relations(boxes, overlap_margin=margin, block=block)
        assert {r: set(v) for r, v in got.items()} == _reference(boxes, margin)
    got = spatial_relations(boxes, gated=False, min_offset=0.1)
    assert {r: set(v) for r, v in got.items()} == _reference(boxes, 0.0, 0.1, gated=False)


_coord = st.floats(-2, 2, allow_nan=False, width=32)
_ext = st.floats(0.0, 0.5, allow_nan=False, width=32)
_boxes = st.lists(st.tuples(st.tuples(_coord, _coord, _coord), st.tuples(_ext, _ext, _ext)),
                  max_size=12)


@settings(max_examples=60, deadline=None)
@given(_boxes)
def test_properties(raw: list) -> None:
    boxes = [Box(i + 1, c, s) for i, (c, s) in enumerate(raw)]
    rel = spatial_relations(boxes)
    seen: set[tuple[int, int]] = set()
    for r in Relation:
        assert rel[r] == {(b, a) for a, b in rel[r.inverse]}  # inverse symmetry
        assert all(a != b for a, b in rel[r])  # no self relations
        assert not (seen & rel[r])  # at most one relation per ordered pair
        seen |= rel[r]
    # the order of the input does not matter
    assert spatial_relations(boxes[::-1]) == rel
    KnowledgeBase.create([KBObject(b.id, f"o{b.id}", ()) for b in boxes], rel)


def test_thousand_objects() -> None:
    rng = np.random.default_rng(0)
    boxes = [Box(i + 1, tuple(rng.uniform(0, 5, 3)), tuple(rng.uniform(0.05, 0.2, 3)))
             for i in range(1000)]
    rel = spatial_relations(boxes)
    assert all(len(rel[r]) == len(rel[r.inverse]) > 0 for r in Relation)
    sample = boxes[:40]
    sub = spatial_relations(sample)
    ids = {b.id for b in sample}
    for r in Relation:  # relations are pairwise: a subset's relations are the restriction
        assert sub[r] == {(a, b) for a, b in rel[r] if a in ids and b in ids}


def test_errors() -> None:
    with pytest.raises(RelationError, match="no geometry"):
        build_kb([KBObject(1, "amsa", ("drink",))])
    with pytest.raises(RelationError, match="duplicate object ids: \\[3\\]"):
        spatial_relations([Box(3, (0, 0, 0), (1, 1, 1)), Box(3, (1, 0, 0), (1, 1, 1))])
    with pytest.raises(RelationError, match="itself"):
        relation_between(Box(1, (0, 0, 0), (1, 1, 1)), Box(1, (0, 0, 0), (1, 1, 1)))
    with pytest.raises(RelationError, match="size must be >= 0"):
        Box(1, (0, 0, 0), (1, -1, 1))
    with pytest.raises(RelationError, match="min_offset"):
        spatial_relations([], min_offset=-1)
    assert issubclass(RelationError, PipelineError)
    assert all(not v for v in spatial_relations([Box(1, (0, 0, 0), (1, 1, 1))]).values())


def test_clutter_scene_relations() -> None:
    from sim import load_scene

    scene = load_scene("clutter")
    kb = build_kb(KBObject(r.id, r.name, r.spec.categories, r.position, r.aabb_size())
                  for r in scene.resolved_objects())
    drinks = kb.with_category("drink")
    assert drinks == {1, 4, 5, 9}
    # "the drink behind the beer": only the sprite
    assert {x for x in drinks if (x, 4) in kb.pairs(Relation.BEHIND)} == {9}
    assert kb.related(3, Relation.ABOVE) == {2} and kb.related(8, Relation.ABOVE) == {7}


def test_points_in_relation() -> None:
    from pipeline.perception.relations import points_in_relation

    coke = Box(1, (0.7, 0.0, 0.81), (0.066, 0.066, 0.122))
    pts = np.array([
        [0.7, 0.2, 0.80],  # left of it, same depth
        [0.7, -0.2, 0.80],  # right
        [0.5, 0.0, 0.80],  # in front
        [0.9, 0.01, 0.80],  # behind
        [0.7, 0.0, 1.00],  # above
        [0.5, 0.3, 0.80],  # diagonal: nothing
    ])
    expect = {Relation.LEFT: 0, Relation.RIGHT: 1, Relation.FRONT: 2, Relation.BEHIND: 3,
              Relation.ABOVE: 4}
    for rel, k in expect.items():
        assert points_in_relation(pts, coke, rel).tolist() == [i == k for i in range(6)]
    assert not points_in_relation(pts, coke, Relation.BELOW).any()
    assert points_in_relation(pts, coke, Relation.LEFT, gated=False)[5]
    # a point is related as a tiny box around it would be
    rng = np.random.default_rng(3)
    cloud = rng.uniform([0.4, -0.4, 0.7], [1.0, 0.4, 1.1], (300, 3))
    boxes = [coke, *(Box(i + 2, tuple(p), (1e-9, 1e-9, 1e-9)) for i, p in enumerate(cloud))]
    rel = spatial_relations(boxes)
    masks = {r: points_in_relation(cloud, coke, r) for r in Relation}
    for r in Relation:
        assert {i + 2 for i in np.nonzero(masks[r])[0]} == {a for a, b in rel[r] if b == 1}
    assert (np.sum(list(masks.values()), axis=0) <= 1).all()  # one relation per point
    # a margin beyond half the landmark's depth leaves no point aligned with it in depth
    assert masks[Relation.LEFT].any()
    assert not points_in_relation(cloud, coke, Relation.LEFT, overlap_margin=0.034).any()
