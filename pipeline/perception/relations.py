"""The spatial relations module: the paper's Eq. 1-2, gated by overlap, and the KB it builds.

For a target object ``a`` and a landmark ``b`` (centres ``(x, y, z)`` and ``(x', y', z')``
in ``base_link``), Eq. 2 picks the relation ``w`` maximising ``v_w . diff`` with

    diff = (x' - x, x - x', y - y', y' - y, z' - z, z - z')
           (front,  behind, left,   right,  below,  above)

i.e. from the robot's point of view "a in front of b" when a is nearer (smaller x), "a
left of b" when a has the larger y (REP 103: y points left; the paper's y axis points the
other way, hence the swapped sign) and "a above b" when a is higher. The winning relation
is the axis of the largest centre offset, with its sign.

Pure Eq. 2 over all pairs relates everything to everything (two objects far apart on a
diagonal get "left"); the paper's Table 1 keeps only relations between objects that are
aligned. This module therefore *gates* each axis by overlap of the boxes on the
perpendicular axis, and takes the argmax among the relations that pass:

- left/right only when the two boxes' x extents overlap (the same row, seen in depth);
- front/behind only when their y extents overlap (one is behind the other);
- above/below only when their footprints overlap (x and y extents: a stack).

A pair with no open gate, or whose best offset is not larger than ``min_offset``, has no
relation. The tolerances are explicit arguments (metres):

- ``overlap_margin``: two extents overlap when they share more than this length. 0 is the
  geometric definition; a positive margin ignores grazing overlaps of noisy perceived
  boxes, a negative one also relates boxes separated by a gap smaller than ``-margin``;
- ``min_offset``: the winning centre offset must exceed it (0: any strict offset);
- ``gated=False`` gives the paper's plain Eq. 2 over all pairs (for comparison).

Candidate pairs (those overlapping in depth or laterally) are found by sorting and
sweeping, then evaluated vectorised in blocks, so 1,000 objects take a fraction of a
second and memory stays bounded. Relations come in inverse pairs by construction:
swapping the two objects negates every offset and keeps every overlap, so (b, a) gets
the inverse of what (a, b) gets.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from pipeline.errors import PipelineError
from pipeline.kb import KBObject, KnowledgeBase, Relation

__all__ = [
    "Box",
    "RelationError",
    "build_kb",
    "points_in_relation",
    "relation_between",
    "relation_probabilities",
    "spatial_relations",
]

Vec3 = tuple[float, float, float]

# Axis order is also the tie-break priority (a stack wins over a row on exact ties), the
# same in both directions of a pair so that inverse symmetry holds.
_AXES = ((2, Relation.ABOVE, Relation.BELOW), (0, Relation.BEHIND, Relation.FRONT),
         (1, Relation.LEFT, Relation.RIGHT))


class RelationError(PipelineError):
    """Objects cannot be related (missing geometry, duplicate ids, bad extents)."""


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box in base_link: ``center`` and full extents ``size`` (metres)."""

    id: int
    center: Vec3
    size: Vec3

    def __post_init__(self) -> None:
        if len(self.center) != 3 or len(self.size) != 3:
            raise RelationError(f"box {self.id}: center and size need three values each")
        if not all(np.isfinite(self.center)) or not all(np.isfinite(self.size)):
            raise RelationError(f"box {self.id}: center and size must be finite")
        if any(s < 0 for s in self.size):
            raise RelationError(f"box {self.id}: size must be >= 0, got {self.size}")

    @classmethod
    def of(cls, obj: KBObject) -> Box:
        """The box of a KB object; it needs ``position`` and ``size``."""
        if obj.position is None or obj.size is None:
            raise RelationError(
                f"object {obj.id} ({obj.name!r}) has no geometry (position and size are "
                "needed to compute spatial relations)")
        return cls(obj.id, obj.position, obj.size)


def _arrays(boxes: Sequence[Box]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    ids = np.array([b.id for b in boxes], dtype=np.int64)
    if len(np.unique(ids)) != len(ids):
        uniq, counts = np.unique(ids, return_counts=True)
        raise RelationError(f"duplicate object ids: {uniq[counts > 1].tolist()}")
    c = np.array([b.center for b in boxes], dtype=np.float64).reshape(-1, 3)
    half = np.array([b.size for b in boxes], dtype=np.float64).reshape(-1, 3) / 2
    return ids, c, c - half, c + half


def _overlapping_pairs(lo: np.ndarray, hi: np.ndarray, margin: float) -> np.ndarray:
    """Codes ``i * n + j`` (i < j) of the intervals ``[lo, hi]`` that share more than
    ``margin``: a sort and a sweep, O(n log n + pairs)."""
    n = len(lo)
    order = np.argsort(lo, kind="stable")
    slo, shi = lo[order], hi[order]
    # Sorted by start, interval b after a overlaps a by min(hi_a, hi_b) - lo_b, so only the
    # b starting at or before hi_a - margin can qualify (at: in floating point, hi_a - lo_b
    # can exceed the margin when lo_b is the rounded hi_a - margin; `keep` decides).
    end = np.searchsorted(slo, shi - margin, side="right")
    first = np.arange(1, n + 1)
    counts = np.maximum(end - first, 0)
    if counts.sum() == 0:
        return np.empty(0, dtype=np.int64)
    a = np.repeat(np.arange(n), counts)
    b = first[a] + (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts))
    keep = np.minimum(shi[a], shi[b]) - np.maximum(slo[a], slo[b]) > margin
    i, j = order[a[keep]], order[b[keep]]
    return np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j)


def spatial_relations(boxes: Iterable[Box], *, overlap_margin: float = 0.0,
                      min_offset: float = 0.0, gated: bool = True, block: int = 1 << 16,
                      ) -> Mapping[Relation, frozenset[tuple[int, int]]]:
    """The six relation sets over ``boxes``: ``(a, b) in result[Relation.LEFT]`` reads
    "a is to the left of b". Every relation appears with its inverse.

    With gating only pairs that overlap in depth or laterally can be related; they are
    found by sorting and sweeping (O(n log n) plus the number of such pairs), so sparse
    scenes of thousands of objects are cheap. ``block`` bounds how many pairs are
    evaluated at once (memory).
    """
    if not np.isfinite(overlap_margin) or not np.isfinite(min_offset) or min_offset < 0:
        raise RelationError("overlap_margin must be finite and min_offset finite and >= 0")
    if block < 1:
        raise RelationError("block must be >= 1")
    items = list(boxes)
    out: dict[Relation, set[tuple[int, int]]] = {r: set() for r in Relation}
    n = len(items)
    if n < 2:
        return MappingProxyType({r: frozenset() for r in Relation})
    ids, c, lo, hi = _arrays(items)
    if gated:  # candidates: pairs overlapping in depth or laterally (stacks are both)
        in_x = _overlapping_pairs(lo[:, 0], hi[:, 0], overlap_margin)
        in_y = _overlapping_pairs(lo[:, 1], hi[:, 1], overlap_margin)
        yi, yj = in_y // n, in_y % n
        also_x = (np.minimum(hi[yi, 0], hi[yj, 0]) - np.maximum(lo[yi, 0], lo[yj, 0])
                  > overlap_margin)
        codes = np.concatenate([in_x, in_y[~also_x]])  # each pair once
    else:
        iu, ju = np.triu_indices(n, 1)
        codes = iu.astype(np.int64) * n + ju
    for start in range(0, len(codes), block):
        chunk = codes[start:start + block]
        ii, jj = chunk // n, chunk % n
        # overlap[p, k]: the extents of pair p along axis k share more than the margin
        overlap = (np.minimum(hi[ii], hi[jj]) - np.maximum(lo[ii], lo[jj])) > overlap_margin
        offset = c[ii] - c[jj]  # target (i) minus landmark (j)
        gates = {
            2: overlap[:, 0] & overlap[:, 1],  # stacks: the footprints overlap
            0: overlap[:, 1],  # front/behind: lateral overlap
            1: overlap[:, 0],  # left/right: overlap in depth
        }
        scores = np.stack([
            np.where(gates[axis] if gated else True, np.abs(offset[:, axis]), -np.inf)
            for axis, _, _ in _AXES])
        best = np.argmax(scores, axis=0)  # first maximum: the tie-break priority
        best_score = np.take_along_axis(scores, best[None], axis=0)[0]
        valid = best_score > min_offset
        for k, (axis, positive, negative) in enumerate(_AXES):
            sel = valid & (best == k)
            if not sel.any():
                continue
            a_ids, b_ids = ids[ii[sel]], ids[jj[sel]]
            up = offset[sel, axis] > 0
            # (a, b) and its inverse (b, a): swapping negates every offset
            for rel, mask in ((positive, up), (negative, ~up)):
                a_l, b_l = a_ids[mask].tolist(), b_ids[mask].tolist()
                out[rel].update(zip(a_l, b_l, strict=True))
                out[rel.inverse].update(zip(b_l, a_l, strict=True))
    return MappingProxyType({r: frozenset(v) for r, v in out.items()})


def relation_between(target: Box, landmark: Box, *, overlap_margin: float = 0.0,
                     min_offset: float = 0.0, gated: bool = True) -> Relation | None:
    """The relation "target REL landmark" by the gated Eq. 2, or ``None``."""
    if target.id == landmark.id:
        raise RelationError(f"object {target.id} cannot be related to itself")
    rel = spatial_relations([target, landmark], overlap_margin=overlap_margin,
                            min_offset=min_offset, gated=gated)
    for r, pairs in rel.items():
        if (target.id, landmark.id) in pairs:
            return r
    return None


def points_in_relation(points: np.ndarray, landmark: Box, relation: Relation, *,
                       overlap_margin: float = 0.0, min_offset: float = 0.0,
                       gated: bool = True) -> np.ndarray:
    """Which 3D points (``(N, 3)`` in base_link) are ``relation`` of ``landmark``: the
    paper's use of the module for Kinect points ("the space to the left of the coke"),
    each point aligned with the landmark on an axis when it lies within the landmark's
    extent (shrunk by ``overlap_margin`` on both sides; the boundary counts). Returns an
    ``(N,)`` bool mask."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not np.isfinite(overlap_margin) or not np.isfinite(min_offset) or min_offset < 0:
        raise RelationError("overlap_margin must be finite and min_offset finite and >= 0")
    rel = Relation(relation)
    c = np.asarray(landmark.center, dtype=np.float64)
    half = np.asarray(landmark.size, dtype=np.float64) / 2
    # a point is aligned on an axis when it is at least the margin inside the extent
    overlap = np.minimum(pts - (c - half), (c + half) - pts) >= overlap_margin
    offset = pts - c
    gates = {2: overlap[:, 0] & overlap[:, 1], 0: overlap[:, 1], 1: overlap[:, 0]}
    scores = np.stack([
        np.where(gates[axis] if gated else True, np.abs(offset[:, axis]), -np.inf)
        for axis, _, _ in _AXES])
    best = np.argmax(scores, axis=0)
    best_score = np.take_along_axis(scores, best[None], axis=0)[0]
    for k, (axis, positive, negative) in enumerate(_AXES):
        if rel in (positive, negative):
            up = offset[:, axis] > 0
            return (best == k) & (best_score > min_offset) & (up if rel is positive else ~up)
    raise RelationError(f"unknown relation {relation!r}")  # pragma: no cover


def relation_probabilities(boxes: Iterable[Box],
                           relations: Mapping[Relation, Iterable[tuple[int, int]]], *,
                           temperature: float = 0.02, overlap_margin: float = 0.0,
                           gated: bool = True) -> Mapping[tuple[Relation, int, int], float]:
    """The probability of each related pair: ``result[(rel, a, b)]`` for every
    ``(a, b) in relations[rel]``.

    It is a softmax over the six gated Eq. 2 scores of the pair, ``v_w . diff`` for
    ``w`` in the six relations (``+d`` and ``-d`` for the centre offset ``d`` on each axis),
    with the relations of a closed gate left out (probability 0) and ``temperature`` in
    metres: ``P(w) = exp(s_w / T) / sum_w' exp(s_w' / T)``. A pair far apart along one
    open axis and aligned on the others gets a probability near 1; a pair with similar
    offsets on two open axes (a diagonal neighbour) about 1/2 for each. (Eq. 1's
    distribution over relations, made explicit.)
    """
    if not np.isfinite(temperature) or temperature <= 0:
        raise RelationError(f"temperature must be > 0 metres, got {temperature}")
    items = {b.id: b for b in boxes}
    keys = [(Relation(rel), int(a), int(b)) for rel, pairs in relations.items()
            for a, b in pairs]
    if not keys:
        return MappingProxyType({})
    # every pair at once: the six scores in the order of _AXES, those of open gates first
    # (the order in which one pair's softmax adds them up), closed ones after with weight 0
    row = {k: i for i, k in enumerate(items)}
    ctr = np.array([items[k].center for k in items], dtype=np.float64).reshape(-1, 3)
    half = np.array([items[k].size for k in items], dtype=np.float64).reshape(-1, 3) / 2
    ia = np.array([row[a] for _, a, _ in keys])
    ib = np.array([row[b] for _, _, b in keys])
    ca, cb, ha, hb = ctr[ia], ctr[ib], half[ia], half[ib]
    overlap = (np.minimum(ca + ha, cb + hb) - np.maximum(ca - ha, cb - hb)) > overlap_margin
    gates = {2: overlap[:, 0] & overlap[:, 1], 0: overlap[:, 1], 1: overlap[:, 0]}
    off = ca - cb
    cols: list[Relation] = []
    score_cols, open_cols = [], []
    for axis, positive, negative in _AXES:
        g = gates[axis] if gated else np.ones(len(keys), dtype=bool)
        cols += [positive, negative]
        score_cols += [off[:, axis], -off[:, axis]]
        open_cols += [g, g]
    scores = np.stack(score_cols, axis=1)
    is_open = np.stack(open_cols, axis=1)
    order = np.argsort(~is_open, axis=1, kind="stable")
    vals = np.take_along_axis(scores, order, axis=1) / temperature
    is_open = np.take_along_axis(is_open, order, axis=1)
    vals[~is_open] = -np.inf
    top = vals.max(axis=1)
    some = np.isfinite(top)
    vals[some] -= top[some, None]
    w = np.exp(vals)
    total = w.sum(axis=1)
    want = np.array([cols.index(r) for r, _, _ in keys])
    where = np.argmax(order == want[:, None], axis=1)
    pick = np.arange(len(keys))
    with np.errstate(invalid="ignore", divide="ignore"):
        prob = w[pick, where] / total
    ok = is_open[pick, where]
    out = {k: float(prob[i]) if ok[i] else 0.0 for i, k in enumerate(keys)}
    return MappingProxyType(out)


def build_kb(objects: Iterable[KBObject], *, overlap_margin: float = 0.0,
             min_offset: float = 0.0, gated: bool = True) -> KnowledgeBase:
    """The knowledge base of ``objects`` (each with ``position`` and ``size``): the objects
    as given and their spatial relations by :func:`spatial_relations`."""
    objs = list(objects)
    boxes = [Box.of(o) for o in objs]
    rel = spatial_relations(boxes, overlap_margin=overlap_margin, min_offset=min_offset,
                            gated=gated)
    return KnowledgeBase.create(objs, rel)
