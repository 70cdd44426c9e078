"""Spatial relations at the overlap margin: extents that touch exactly or share exactly
the margin, the rounding of ``hi - margin``, and the tolerances' own checks (issue 15: the
mutation run found these limits untested)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pipeline.kb import Relation
from pipeline.perception.relations import (
    Box,
    RelationError,
    _overlapping_pairs,
    relation_between,
    spatial_relations,
)

# (axis, relation when the target's centre is larger, when smaller), in the documented
# tie-break order: a stack, then depth, then a row
_AXES = ((2, Relation.ABOVE, Relation.BELOW), (0, Relation.BEHIND, Relation.FRONT),
         (1, Relation.LEFT, Relation.RIGHT))


def _reference(boxes: list[Box], margin: float) -> dict[Relation, set[tuple[int, int]]]:
    """The gated Eq. 2 pair by pair, exact ties going to the earlier axis of ``_AXES``."""
    out: dict[Relation, set[tuple[int, int]]] = {r: set() for r in Relation}
    for a, b in itertools.permutations(boxes, 2):
        ov = [min(a.center[k] + a.size[k] / 2, b.center[k] + b.size[k] / 2)
              - max(a.center[k] - a.size[k] / 2, b.center[k] - b.size[k] / 2) > margin
              for k in range(3)]
        gate = {2: ov[0] and ov[1], 0: ov[1], 1: ov[0]}
        best = None
        for axis, up, down in _AXES:
            d = a.center[axis] - b.center[axis]
            if gate[axis] and (best is None or abs(d) > best[0]):
                best = (abs(d), up if d > 0 else down)
        if best is not None and best[0] > 0:
            out[best[1]].add((a.id, b.id))
    return out


@pytest.mark.parametrize("kwargs", [
    {"overlap_margin": math.nan}, {"overlap_margin": math.inf},
    {"overlap_margin": -math.inf}, {"min_offset": math.nan}, {"min_offset": math.inf},
    {"min_offset": -0.001}])
def test_each_tolerance_must_be_finite(kwargs: dict[str, float]) -> None:
    boxes = [Box(1, (0, 0, 0), (1, 1, 1)), Box(2, (2, 0, 0), (1, 1, 1))]
    with pytest.raises(RelationError, match="overlap_margin must be finite and min_offset "
                                            "finite and >= 0"):
        spatial_relations(boxes, **kwargs)


@pytest.mark.parametrize("margin", [0.0, 0.25, -0.25])
def test_extents_that_share_exactly_the_margin_do_not_open_a_gate(margin: float) -> None:
    # depth (x) extents 0..1 and 1 - margin..2 - margin share exactly the margin: not more,
    # so the pair is not in one row (no left/right) and not a stack (no above/below) even
    # with b two metres higher; the lateral (y) extents overlap, so b is behind a
    a = Box(1, (0.5, 0.0, 0.0), (1.0, 1.0, 1.0))
    b = Box(2, (1.5 - margin, 0.25, 2.0), (1.0, 1.0, 1.0))
    assert relation_between(b, a, overlap_margin=margin) is Relation.BEHIND
    assert relation_between(a, b, overlap_margin=margin) is Relation.FRONT
    # a quarter metre more depth overlap makes the pair a stack (c above a) instead
    c = Box(3, (1.25 - margin, 0.25, 2.0), (1.0, 1.0, 1.0))
    assert relation_between(c, a, overlap_margin=margin) is Relation.ABOVE
    # depth and lateral extents that both share exactly the margin: no relation at all
    d = Box(4, (1.5 - margin, 1.5 - margin, 0.0), (1.0, 1.0, 1.0))
    assert relation_between(d, a, overlap_margin=margin) is None


@pytest.mark.parametrize("margin", [0.0, 0.25, -0.25, 0.5])
def test_a_lattice_of_touching_boxes_matches_the_pairwise_definition(margin: float) -> None:
    # centres on a grid of quarter metres, sizes of half and whole metres: many extents
    # touch exactly or share exactly the margin, all in exact binary arithmetic
    rng = np.random.default_rng(15)
    boxes = [Box(i + 1, tuple(float(v) for v in rng.integers(0, 9, 3) / 4),
                 tuple(float(v) for v in rng.choice([0.5, 1.0], 3)))
             for i in range(40)]
    boxes = list({b.center: b for b in boxes}.values())  # no two with the same centre
    for block in (1, 64):
        got = spatial_relations(boxes, overlap_margin=margin, block=block)
        assert {r: set(v) for r, v in got.items()} == _reference(boxes, margin)


def test_a_pair_sharing_more_than_the_margin_after_rounding_is_related() -> None:
    # 1.0 - 0.3 rounds down to 0.7 (0.6999999999999999556), so a box starting there shares
    # 1.0 - 0.7 = 0.30000000000000004 > 0.3 of the other's depth: in one row, as the
    # pairwise definition says
    a = Box(1, (0.5, 0.0, 0.0), (1.0, 0.2, 0.2))
    start = 1.0 - 0.3
    b = Box(2, (start + 0.5, 2.0, 0.0), (1.0, 0.2, 0.2))
    assert b.center[0] - b.size[0] / 2 == start and 1.0 - start > 0.3
    assert relation_between(b, a, overlap_margin=0.3) is Relation.LEFT
    got = spatial_relations([a, b], overlap_margin=0.3)
    assert {r: set(v) for r, v in got.items()} == _reference([a, b], 0.3)


def _brute_pairs(lo: list[float], hi: list[float], margin: float) -> set[int]:
    n = len(lo)
    return {i * n + j for i, j in itertools.combinations(range(n), 2)
            if min(hi[i], hi[j]) - max(lo[i], lo[j]) > margin}


@pytest.mark.parametrize("lo, hi, margin", [
    ([0.0, 2.0, 4.0], [1.0, 3.0, 5.0], 0.0),  # apart: no pair at all
    ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], 0.0),  # touching end to start
    ([0.0, 0.75, 1.5], [1.0, 1.75, 2.5], 0.25),  # sharing exactly the margin
    ([0.0, 0.75, 1.5], [1.0, 1.75, 2.5], 0.125),  # sharing more than the margin
    ([0.0, 1.25, 0.5], [1.0, 2.0, 0.5], -0.25),  # a gap of exactly -margin, a point
    ([0.0, 1.0 - 0.3, 5.0], [1.0, 1.7, 6.0], 0.3),  # the rounded start above
])
def test_the_sweep_finds_exactly_the_intervals_that_share_more_than_the_margin(
        lo: list[float], hi: list[float], margin: float) -> None:
    got = _overlapping_pairs(np.array(lo), np.array(hi), margin)
    assert sorted(got.tolist()) == sorted(_brute_pairs(lo, hi, margin))
