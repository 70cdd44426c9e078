"""Splitting clusters that hold several objects: stacks and objects that touch.

Distance alone merges objects that touch (the sample's ice tea stands on the porridge;
boxes stand side by side on real tables). Two kinds of cue split them:

- geometric, from the cluster's points (:func:`layer_heights`): the cluster's *height
  profile*, its footprint (the extent of its points in x and y) per horizontal slice of
  ``layer_bin_m``. Going down, a stack's footprint grows abruptly where the upper object
  ends (by at least ``layer_min_step_m`` and ``layer_min_shrink`` of its width within two
  slices), while one object's outline changes gradually (a bottle's shoulder) or not at
  all. Both parts must be at least ``min_part_height_m`` tall, so a mug's handle or a
  bottle's cap does not split an object. The width is the larger extent; where it
  shows no step, the caller may read the profile again by the footprint's area
  (``area=True``: the least rectangle of each slice seen from above), which shrinks with
  every side of the footprint (a flat box on a larger one whose top is half covered).
  Depth discontinuities in the organised image are the second geometric cue
  (:func:`pipeline.perception.segment.depth_edge_parts`);
- recognition (:func:`recognition_split`): a cluster that is taller than any library
  object it looks like is tried at the heights where a library object would end (its
  bottom plus a library height, its top minus one, and the geometric candidates); a
  split is kept when the part above and the part below are recognised as two different
  library objects whose heights agree with the parts' (the size filter). A cluster
  recognised as one library object but taller than it is cut where that object ends
  when only one of the two parts is recognised (the other object of the stack shows no
  features: hidden, clipped by the image border, or plain).

A footprint step found by the height profile is either a stack or two objects side by
side (a tall box beside a low one: going down, the footprint grows where the low box's
top is reached). :func:`side_by_side` tells them apart by where the lower part's extra
footprint lies: a stack's lower object shows around the upper one (in front of it,
behind it or on both sides), while a low object beside a tall one lies entirely beyond
one edge of the tall one's footprint. One view cannot tell that from a stack whose
upper object is flush with its lower one on three sides; that case is read as side by
side, unless the lower part's face runs on across the cut: the lower part's points just
below the step, within :data:`SIDE_BAND_M` of the cut on either side, lie on one plane
(:func:`one_face`), and that face ends at the step (the upper part's points just above
it are not on its plane); then the cut would run through one box's face (the lower object
of a stack, wider than the upper one on one side only), and it is a stack. Two objects
side by side show two faces there (a box's front and the top or side of the other, or
two curved faces), or one face that runs on up the tall one (their fronts flush), which
stays side by side.

A depth discontinuity separates a can's lid from its side when the rim hides part of
a recessed lid; :func:`join_top_faces` joins such a part again: a horizontal surface (less
than ``min_part_height_m`` of height) not on the table, at the height of the top of
another depth part (within half of ``min_part_height_m``) is that part's top face.

The functions return split heights (metres, in the frame's z), or the vertical plane of a
side-by-side cut; the caller cuts the cluster there.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from pipeline.perception.geometry import column_percentiles, sample_points, turned
from pipeline.perception.profile import PROFILE_POINTS, layer_heights
from pipeline.perception.segment import connected_components

__all__ = [
    "CONTAINER_SAGITTA_M",
    "PROFILE_POINTS",
    "RESTING_GAP_M",
    "SIDE_BAND_M",
    "SIDE_MARGIN_M",
    "SIDE_PLANE_DEG",
    "SIDE_STRAY",
    "PartGuess",
    "SideCut",
    "join_top_faces",
    "layer_heights",
    "merge_nested",
    "one_face",
    "overlapping_footprints",
    "recognition_split",
    "resting_heights",
    "side_by_side",
    "size_consistent",
]


SIDE_MARGIN_M = 0.01
"""A lower point lies outside the upper part's footprint when it is more than this
(metres) beyond the footprint's box (its 1st to 99th percentiles in x and y): the Kinect's
noise and the flying pixels at edges are well under it."""

SIDE_STRAY = 0.03
"""At most this fraction of the lower part's outside points may lie off the one side a
side-by-side neighbour occupies (noise); more, and the lower object shows around the
upper one: a stack."""


@dataclass(frozen=True, slots=True)
class SideCut:
    """A vertical cut of a cluster's lower part: along ``axis`` (0 for x, 1 for y) at
    ``at`` (metres, half :data:`SIDE_MARGIN_M` beyond the upper part's footprint, so that
    the tall object's own points stay with it), the tall object on the side of
    ``sign * (v - at) <= 0``; the upper part is the tall object's."""

    axis: int
    at: float
    sign: int

    def tall(self, xy: np.ndarray) -> np.ndarray:
        """Which of the points (``(N, 2)`` or more columns) belong to the tall object."""
        return self.sign * (np.asarray(xy)[:, self.axis] - self.at) <= 0


def side_by_side(upper: np.ndarray, lower: np.ndarray, min_points: int,
                 min_width_m: float) -> SideCut | None:
    """Whether a cluster cut by its height profile into ``upper`` and ``lower`` points
    (``(N, 3)``) is two objects side by side rather than a stack (see the module
    docstring), and the vertical cut between them; ``None`` for a stack. The low
    object must keep ``min_points`` points and be ``min_width_m`` wide beyond the edge."""
    up = np.asarray(upper, dtype=np.float64)[:, :2]
    low = np.asarray(lower, dtype=np.float64)[:, :2]
    if len(up) < min_points or len(low) < min_points:
        return None
    ulo, uhi = column_percentiles(up, (1, 99))
    outside = np.any((low < ulo - SIDE_MARGIN_M) | (low > uhi + SIDE_MARGIN_M), axis=1)
    out = low[outside]
    if len(out) < min_points:
        return None
    for axis in (0, 1):
        for sign, edge in ((1, uhi[axis]), (-1, ulo[axis])):
            beyond = sign * (out[:, axis] - edge) > 0
            if beyond.mean() < 1 - SIDE_STRAY:
                continue
            v = out[beyond, axis]
            width = float(np.max(v) - np.min(v)) if len(v) else 0.0
            if width >= min_width_m:
                cut = SideCut(axis, float(edge) + sign * SIDE_MARGIN_M / 2, sign)
                step = float(np.percentile(np.asarray(upper)[:, 2], 1))
                return None if one_face(np.asarray(lower, dtype=np.float64), cut,
                                        step, np.asarray(upper, dtype=np.float64)) else cut
    return None


SIDE_BAND_M = 0.02
"""The lower part's points within this distance (metres) of a side-by-side cut, on each
side, and more than :data:`SIDE_MARGIN_M` below the step, make the two faces that
:func:`one_face` compares."""

SIDE_PLANE_DEG = 10.0
"""Two face patches are one face when their planes' normals are within this angle
(degrees) and the one's points are within :data:`SIDE_MARGIN_M` / 2 (median) of the
other's plane; each patch must itself be a plane (RMS residual under that distance)."""


def _plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centroid, unit normal and RMS residual of the least-squares plane of points."""
    c = points.mean(axis=0)
    _, sv, vt = np.linalg.svd(points - c, full_matrices=False)
    return c, vt[2], float(sv[2] / np.sqrt(len(points)))


def one_face(lower: np.ndarray, cut: SideCut, step_z: float, upper: np.ndarray,
             min_points: int = 20) -> bool:
    """Whether the lower part's points (``(N, 3)``) below ``step_z`` (the upper part's
    bottom) lie on one plane across the side-by-side ``cut`` (see the module docstring):
    two patches of :data:`SIDE_BAND_M` either side of it, each of at least
    ``min_points`` points, planar, with the same plane (:data:`SIDE_PLANE_DEG`), a face
    that ends at the step: at most a third of the ``upper`` points within
    :data:`SIDE_BAND_M` of the cut and above the step lie on it (else the tall side's
    face runs on up: a tall box flush with a low one beside it)."""
    v = lower[:, cut.axis] - cut.at
    near = (np.abs(v) < SIDE_BAND_M) & (lower[:, 2] < step_z - SIDE_MARGIN_M)
    tall = cut.sign * v <= 0
    a, b = lower[near & tall], lower[near & ~tall]
    if len(a) < min_points or len(b) < min_points:
        return False
    tol = SIDE_MARGIN_M / 2
    ca, na, ra = _plane(a)
    _, nb, rb = _plane(b)
    if ra > tol or rb > tol:
        return False
    if abs(float(na @ nb)) < np.cos(np.radians(SIDE_PLANE_DEG)):
        return False
    if float(np.median(np.abs((b - ca) @ na))) >= tol:
        return False
    vu = upper[:, cut.axis] - cut.at
    c = upper[(cut.sign * vu <= 0) & (-vu * cut.sign < SIDE_BAND_M)
              & (upper[:, 2] < step_z + SIDE_BAND_M)]
    return len(c) < min_points or float(np.mean(np.abs((c - ca) @ na) < tol)) <= 1 / 3


def join_top_faces(points: np.ndarray, parts: list[np.ndarray], floor_z: float,
                   min_part_height_m: float) -> list[np.ndarray]:
    """Depth-edge parts of one cluster (pixel indices into ``points``) with each part
    that is another's top face joined to it (see the module docstring; the parts in
    their order, a joined one where its first member was, its indices sorted)."""
    if len(parts) < 2:
        return parts
    q = np.array([np.percentile(sample_points(points, p)[:, 2], (1, 50, 99))
                  for p in parts])
    flat = ((q[:, 2] - q[:, 0] < min_part_height_m)
            & (q[:, 0] - floor_z >= min_part_height_m))
    into = list(range(len(parts)))
    for i in np.flatnonzero(flat).tolist():
        gap = np.abs(q[:, 2] - q[i, 1])
        gap[flat] = np.inf  # a top face belongs to a part with sides
        j = int(np.argmin(gap))
        if gap[j] <= min_part_height_m / 2:
            into[i] = j
    if into == list(range(len(parts))):
        return parts
    out: list[np.ndarray] = []
    for j in range(len(parts)):
        if into[j] == j:
            members = [parts[i] for i in range(len(parts)) if into[i] == j]
            out.append(members[0] if len(members) == 1 else np.sort(np.concatenate(members)))
    return out


def merge_nested(points: np.ndarray, clusters: list[np.ndarray],
                  samples: list[np.ndarray | None] | None = None,
                  percentiles: Callable[[np.ndarray, tuple[float, ...]], np.ndarray]
                  = column_percentiles, view: float = 0.0,
                  ) -> tuple[list[np.ndarray], list[np.ndarray | None]]:
    """Clusters that occupy one footprint at the same heights are one object: the inside
    of a bowl or a cup, cut from its outside where the sensor misses the thin rim. (Two
    objects cannot share a footprint at the same height; a stack's parts are at different
    heights and stay apart.) So are a container's outside front and its inside back,
    seen over a rim the sensor misses (:func:`_walls`, :func:`_walls_bend`; ``view``: the
    heading away from the sensor, :func:`~pipeline.perception.geometry.view_heading`).
    With the clusters' :func:`sample_points` (``samples``), the merged clusters come with
    theirs (``None`` for a merger); ``percentiles`` computes their percentiles
    (``column_percentiles``, or a frame's cached :func:`sample_percentiles`)."""
    n = len(clusters)
    smp: list[np.ndarray | None] = (list(samples) if samples is not None
                                    else [None] * n)
    if n < 2:
        return clusters, smp
    every = [sample_points(points, c) if sm is None else sm
             for c, sm in zip(clusters, smp, strict=True)]
    q = np.array([percentiles(sm, (5, 95)) for sm in every])
    lo, hi = q[:, 0], q[:, 1]
    iu, ju = np.triu_indices(n, 1)
    inter = np.clip(np.minimum(hi[iu], hi[ju]) - np.maximum(lo[iu], lo[ju]), 0, None)
    ext = hi - lo
    area = ext[:, 0] * ext[:, 1]
    flat = inter[:, 0] * inter[:, 1] > 0.5 * np.minimum(area[iu], area[ju])
    level = inter[:, 2] > 0.5 * np.minimum(ext[iu, 2], ext[ju, 2])
    both = flat & level
    # container walls: at the same heights, side by side or one behind the other within
    # about a width (in any direction: the view's is tested below)
    sep = np.maximum(np.maximum(lo[ju, :2] - hi[iu, :2], lo[iu, :2] - hi[ju, :2]).max(axis=1), 0)
    wide = np.maximum(ext[iu, :2].max(axis=1), ext[ju, :2].max(axis=1))
    cand = np.flatnonzero(level & ~flat & (sep <= 2 * wide))
    if len(cand):
        boxes: dict[int, np.ndarray] = {}
        bends: dict[int, float] = {}

        def box(k: int) -> np.ndarray:
            """The cluster's 5-95 % box along and across the view."""
            if k not in boxes:
                t = turned(every[k], view)
                boxes[k] = q[k] if t is every[k] else column_percentiles(t, (5, 95))
            return boxes[k]

        def bend(k: int) -> float:
            if k not in bends:
                bends[k] = _sagitta(turned(every[k], view))
            return bends[k]

        for m in cand:
            a, b = int(iu[m]), int(ju[m])
            both[m] = _walls(box(a), partial(bend, a), box(b), partial(bend, b))
    if not both.any():
        return clusters, smp
    lab = connected_components(n, iu[both], ju[both])
    groups = [np.flatnonzero(lab == r) for r in np.unique(lab)]
    return ([np.concatenate([clusters[i] for i in g]) for g in groups],
            [smp[g[0]] if len(g) == 1 else None for g in groups])


def _walls(a: np.ndarray, bend_a: Callable[[], float], b: np.ndarray,
           bend_b: Callable[[], float]) -> bool:
    """Whether two clusters (their 5-95 % boxes ``(2, 3)`` along and across the view, and
    their :func:`_sagitta`, computed only when asked for) are a container's walls: at the
    same heights (half the lower one's height in common) and sides (half the narrower's
    width), at most about as far apart as wide (the gap along the view at most the
    wider's width), the nearer bent towards the sensor and the farther away from it
    (:func:`_walls_bend`)."""
    (alo, ahi), (blo, bhi) = a, b
    inter = np.minimum(ahi, bhi) - np.maximum(alo, blo)
    ea, eb = ahi - alo, bhi - blo
    return bool(inter[2] > 0.5 * min(ea[2], eb[2]) and inter[1] > 0.5 * min(ea[1], eb[1])
                and max(blo[0] - ahi[0], alo[0] - bhi[0]) <= max(ea[1], eb[1])
                and _walls_bend(alo[0] <= blo[0], bend_a(), bend_b()))


CONTAINER_SAGITTA_M = 0.01
"""A wall seen from above bends by at least this (metres, the sagitta of the parabola
fitted to its footprint across its width): towards the sensor for a container's outside,
away from it for its inside; a box's face is straight."""


def _walls_bend(first_nearer: bool, first: float, second: float) -> bool:
    """Whether two walls (their :func:`_sagitta`) are a container's outside front, bent
    towards the sensor, and its inside back, bent away."""
    near, far = (first, second) if first_nearer else (second, first)
    return near >= CONTAINER_SAGITTA_M and far <= -CONTAINER_SAGITTA_M


def _sagitta(sample: np.ndarray) -> float:
    """How far a cluster's footprint bends towards the sensor (metres, negative: away
    from it): the parabola ``x = a + b y + c y^2`` fitted to its points (least squares),
    ``c`` times the square of half its width (5-95 % of y). The sensor looks along +x."""
    p = np.asarray(sample, dtype=np.float64)
    if len(p) < 3:
        return 0.0
    y = p[:, 1] - p[:, 1].mean()
    coef = np.linalg.lstsq(np.column_stack([np.ones_like(y), y, y * y]), p[:, 0],
                           rcond=None)[0]
    lo, hi = np.percentile(y, (5, 95))
    return float(coef[2] * ((hi - lo) / 2) ** 2)


RESTING_GAP_M = 0.05
"""A depth part rests on a nearer part below it when its lowest points are at most this
far above that part's top (metres): something thin may lie hidden between them (a
chocolate box lying flat is 2.5 cm high); farther up, it rests on something else."""


def resting_heights(points: np.ndarray, members: np.ndarray, parts: list[np.ndarray],
                    samples: list[np.ndarray], floors: list[float],
                    min_part_height_m: float, min_points: int,
                    tolerance_m: float = 0.01, view: float = 0.0,
                    ) -> tuple[list[float], list[tuple[np.ndarray, float]]]:
    """What each depth part of one cluster (``members``, the points of its ``parts``, whose
    :func:`sample_points` are ``samples``) stands on: its table height in ``floors``,
    unless its lowest points (1st percentile) are at least ``min_part_height_m`` above
    it, and at most :data:`RESTING_GAP_M` above and not more than ``tolerance_m`` below
    the top (99th percentile) of a part nearer the sensor (less x along ``view``, the
    heading away from it) that spans the same sides (across the view, by half the
    narrower's width) and reaches beyond its front: then it rests there, at its lowest
    points (on that part, or on something hidden on it: the image's top border may cut
    off its own top, so its lowest points are its bottom). A part standing on the table
    behind a nearer one is seen down to below the nearer one's top (the sensor looks
    down over it) and keeps the table.

    Also the objects between a resting part and the part under it, where the gap is at
    least ``min_part_height_m``: the cluster's points in no part (a dark surface's few
    readings, too scattered for a depth part of their own) within the gap's heights and
    the two parts' sides, when there are at least ``min_points``; each with the height
    it stands on (the lower part's top)."""
    stats = [column_percentiles(turned(sm, view), (1, 99)) for sm in samples]
    out = list(floors)
    between: list[tuple[np.ndarray, float]] = []
    for i, (lo, hi) in enumerate(stats):
        if lo[2] - floors[i] < min_part_height_m:
            continue
        for j, (lo2, hi2) in enumerate(stats):
            if j == i or lo2[0] >= lo[0] or hi2[0] <= lo[0] \
                    or not -tolerance_m <= lo[2] - hi2[2] <= RESTING_GAP_M:
                continue
            inter = min(hi[1], hi2[1]) - max(lo[1], lo2[1])
            if inter > 0.5 * min(hi[1] - lo[1], hi2[1] - lo2[1]):
                out[i] = float(lo[2])
                if lo[2] - hi2[2] >= min_part_height_m:
                    mid = _left_between(points, members, parts, (float(hi2[2]), float(lo[2])),
                                        (min(lo[1], lo2[1]), max(hi[1], hi2[1])), view)
                    if len(mid) >= min_points:
                        between.append((mid, float(hi2[2])))
                break
    return out, between


def _left_between(points: np.ndarray, members: np.ndarray, parts: list[np.ndarray],
                  heights: tuple[float, float], sides: tuple[float, float], view: float,
                  ) -> np.ndarray:
    """The points of ``members`` in none of ``parts``, strictly between the ``heights``
    and within the ``sides`` (across the ``view``)."""
    left = np.setdiff1d(members, np.concatenate(parts), assume_unique=True)
    q = turned(points[left], view)
    inside = ((q[:, 2] > heights[0]) & (q[:, 2] < heights[1])
              & (q[:, 1] >= sides[0]) & (q[:, 1] <= sides[1]))
    return left[inside]


def overlapping_footprints(points: np.ndarray, parts: list[np.ndarray],
                           fraction: float = 0.5, view: float = 0.0) -> bool:
    """Whether two of the parts' x-y bounding boxes overlap by more than ``fraction`` of
    the smaller one's area, or two of them are a container's walls (:func:`_walls`, as
    in :func:`merge_nested`; ``view``: the heading away from the sensor)."""
    samples = [sample_points(points, idx) for idx in parts]
    boxes = [column_percentiles(sm, (5, 95)) for sm in samples]
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            (alo, ahi), (blo, bhi) = boxes[i], boxes[j]
            inter = np.clip(np.minimum(ahi, bhi) - np.maximum(alo, blo), 0, None)
            small = min(np.prod(ahi[:2] - alo[:2]), np.prod(bhi[:2] - blo[:2]))
            if small > 0 and inter[0] * inter[1] > fraction * small:
                return True
    seen = [turned(sm, view) for sm in samples]
    walls = [column_percentiles(t, (5, 95)) for t in seen]
    return any(_walls(walls[i], partial(_sagitta, seen[i]), walls[j], partial(_sagitta, seen[j]))
               for i in range(len(walls)) for j in range(i + 1, len(walls)))


def size_consistent(measured: Sequence[float], library_size: Sequence[float],
                    tolerance: float, top_seen: bool = True) -> bool:
    """The paper's false-positive filter on one object: its measured height is within
    ``tolerance`` (a fraction) of the library's (``top_seen`` False: the image's border
    cuts off its top, and it may be any shorter), and its horizontal extent is not
    larger than the library's largest horizontal diagonal by more than ``tolerance`` (a
    partial view may show less of an object, never more)."""
    mx, my, mz = (float(v) for v in measured)
    lx, ly, lz = (float(v) for v in library_size)
    if lz <= 0 or not _height_fits(mz, lz, tolerance, top_seen):
        return False
    diag = float(np.hypot(lx, ly))
    return max(mx, my) <= diag * (1 + tolerance)


@dataclass(frozen=True, slots=True)
class PartGuess:
    """A recognised part: its name, score and library height (metres)."""

    name: str
    score: float
    height_m: float


def recognition_split(bottom: float, top: float, library_heights: Sequence[float],
                      geometric: Sequence[float], guess: Callable[[float, bool],
                                                                  PartGuess | None],
                      *, min_part_height_m: float, tolerance: float,
                      max_candidates: int = 12, expected: PartGuess | None = None,
                      top_seen: bool = True,
                      ) -> tuple[float, PartGuess | None, PartGuess | None] | None:
    """The best height at which to cut a cluster spanning ``[bottom, top]`` into two
    recognised objects, or ``None``.

    ``guess(z, upper)`` recognises the part above (``upper``) or below the cut at ``z``.
    Candidates are the geometric cues first, then ``top - h`` and ``bottom + h`` for the
    library heights ``h`` in the given order (the likeliest objects first), the first
    ``max_candidates`` distinct ones (1 cm apart) are tried; a cut is accepted when both
    parts are recognised as different objects whose library heights agree with the
    parts' heights within ``tolerance``; the first accepted cut (the likeliest) wins.

    ``expected`` is what recognition made of the whole cluster when the size filter
    rejected it (verified, but the cluster is taller than that object): when no cut gives
    two recognised objects, the cluster is cut where that object would end, at its top
    (``top - h``) or its bottom (``bottom + h``), if the part on that side is recognised as
    that object again and the other part is not (the other object of the stack, hidden or
    featureless: its guess is ``None``). Of the two ends, the part with more verified
    matches wins.

    ``top_seen`` False: the cluster's top is not in the image (its pixels reach the
    image's upper border), so ``top`` is only a lower bound of the stack's: no cut is
    placed from the top (``top - h``), and the upper part may be shorter than its object
    (not taller by more than ``tolerance``).
    """
    span = top - bottom
    cands: list[float] = list(geometric)
    for h in library_heights:  # in the caller's order of likelihood
        cands.extend((top - float(h), bottom + float(h)) if top_seen else (bottom + float(h),))
    seen: list[float] = []
    for z in cands:
        if (z - bottom >= min_part_height_m and top - z >= min_part_height_m
                and all(abs(z - s) > 0.01 for s in seen)):
            seen.append(z)
    for z in seen[:max_candidates]:
        up = guess(z, True)
        if up is None or not _height_fits(top - z, up.height_m, tolerance, top_seen):
            continue
        low = guess(z, False)
        if low is None or low.name == up.name or abs(
                (z - bottom) - low.height_m) > tolerance * low.height_m:
            continue
        if span > 0:
            return (z, up, low)
    if expected is None or span <= 0:
        return None
    return _one_sided(bottom, top, expected, guess, min_part_height_m, tolerance, top_seen)


def _height_fits(measured: float, height: float, tolerance: float, top_seen: bool) -> bool:
    """A part ``measured`` high is an object ``height`` high, within ``tolerance`` (a
    fraction); with its top not seen, it may be any shorter."""
    if top_seen:
        return abs(measured - height) <= tolerance * height
    return measured - height <= tolerance * height


def _one_sided(bottom: float, top: float, expected: PartGuess,
               guess: Callable[[float, bool], PartGuess | None], min_part_height_m: float,
               tolerance: float, top_seen: bool = True,
               ) -> tuple[float, PartGuess | None, PartGuess | None] | None:
    """The cut of :func:`recognition_split` that leaves ``expected`` at one end of the
    cluster and an unrecognised object at the other (see there), or ``None``."""
    h = expected.height_m
    best: tuple[float, float, PartGuess | None, PartGuess | None] | None = None
    ends = ((top - h, True), (bottom + h, False)) if top_seen else ((bottom + h, False),)
    for z, upper in ends:
        if z - bottom < min_part_height_m or top - z < min_part_height_m:
            continue
        mine = guess(z, upper)
        if mine is None or mine.name != expected.name:
            continue
        other = guess(z, not upper)
        if other is not None and other.name == expected.name:
            continue  # the same object on both sides: one object, no stack
        if other is not None and not _height_fits(
                (z - bottom) if upper else (top - z), other.height_m, tolerance,
                upper or top_seen):
            other = None  # a name whose height does not fit the part: unknown
        if best is None or mine.score > best[0]:
            best = (mine.score, z, mine if upper else other, other if upper else mine)
    return None if best is None else best[1:]
