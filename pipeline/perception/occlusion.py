"""One object seen in pieces: the parts of a surface that a nearer object cuts apart.

An object behind a bottle shows the sensor a strip on each side of it; a dark print
returns no depth over a band of the label. Euclidean clustering sees two clusters there
(the points on the two sides are farther apart than the clustering distance), and each is
a part of the truth, often too small or too narrow to be recognised, whose box gives the
object's relations wrongly.

:func:`occluded_pieces` finds the pairs of clusters that are one surface interrupted in
the image, by the evidence of the organised depth image only:

- along a row (or a column), one cluster's last pixel and the other's first are at most
  :attr:`OcclusionConfig.max_gap_m` apart at their depth, and every pixel between them is
  *nearer* than both (the occluder: its depth smaller by more than the depth-jump
  tolerance) or has no reading at all; nothing farther and nothing at the same depth lies
  between them (that would be the table or another object seen in the gap: a gap that is
  seen is no occlusion);
- the two facing pixels are at one depth (within the depth-jump tolerance plus 2 % of the
  depth, the rule of :func:`pipeline.perception.segment.depth_edge_parts`): the surface
  goes on behind the occluder;
- this holds on most of the rows (columns) the two clusters share
  (:attr:`OcclusionConfig.min_row_fraction`, and at least
  :attr:`OcclusionConfig.min_rows`), so that a single pixel's coincidence does not join
  them;
- the two clusters reach the same height above the table (their tops within
  :attr:`OcclusionConfig.max_top_step_m`, the layer step of the height profile: a lower
  object and a taller one are not one box).

Two objects of one height standing in a line behind one occluder pass the same test; one
view cannot tell them from one object (the object library can: a name for each piece
from recognition keeps them apart, see :mod:`pipeline.perception.naming`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.perception.geometry import column_range, sample_points
from pipeline.perception.segment import connected_components

__all__ = ["OcclusionConfig", "occluded_pieces"]

_STAT_PIXELS = 500
"""A piece's height and footprint come from a regular subsample of at most this many of
its points."""

_DEPTH_SAMPLE = 16
"""A piece's depth, which turns ``max_gap_m`` into pixels, is the least of a regular
sample of at most this many of its readings (its nearest part, roughly)."""


@dataclass(frozen=True, slots=True)
class OcclusionConfig:
    """The limits of :func:`occluded_pieces` (physical units; defaults hold for a
    Kinect-class sensor on a table top)."""

    max_gap_m: float = 0.12
    """The widest hidden span bridged (metres at the pieces' depth): the width of the
    objects that stand in front of others on a table top (bottles, cans, boxes)."""
    min_rows: int = 3
    """Rows (or columns) on which the two pieces must face each other across the gap."""
    min_row_fraction: float = 0.6
    """... and the fraction of the rows (columns) they share that must do so."""
    max_top_step_m: float = 0.02
    """The two pieces' tops lie within this of each other (metres)."""
    min_piece_points: int = 15
    """Clusters with fewer points take no part (single flying pixels)."""


def _run_ends(pix: np.ndarray, w: int, by_column: bool,
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(lines, first, last)``: for each image row (``by_column``: column) the pixels of
    ``pix`` lie on, their first and last position along it."""
    ys = pix // w
    xs = pix - ys * w
    if len(pix) > 1 and bool(np.any(pix[1:] < pix[:-1])):
        order = np.argsort(pix, kind="stable")  # raster order: rows, then columns
        ys, xs = ys[order], xs[order]
    if by_column:
        # columns, then rows: a stable sort of the raster order by column (a radix sort
        # of small integers)
        order = np.argsort(xs.astype(np.uint16) if w <= 1 << 16 else xs, kind="stable")
        ys, xs = xs[order], ys[order]
    change = np.flatnonzero(ys[1:] != ys[:-1]) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change - 1, [len(ys) - 1]])
    return ys[starts], xs[starts], xs[stops]


def _faces(depth: np.ndarray, lines: np.ndarray, a_end: np.ndarray, b_start: np.ndarray,
           by_column: bool, jump_m: float, max_gap_px: float) -> np.ndarray:
    """Per line, whether the pixel ``a_end`` and ``b_start`` face each other across a gap
    hidden by something nearer (or unread), as the module docstring says (all lines at
    once: the gaps' pixels gathered into one array)."""
    img = depth.T if by_column else depth
    y = np.asarray(lines, dtype=np.int64)
    x0 = np.asarray(a_end, dtype=np.int64)
    x1 = np.asarray(b_start, dtype=np.int64)
    gap = x1 - x0 - 1
    za, zb = img[y, x0].astype(np.float64), img[y, x1].astype(np.float64)
    near = np.fmin(za, zb)
    tol = jump_m + 0.02 * near
    with np.errstate(invalid="ignore"):
        ok = (gap >= 1) & (gap <= max_gap_px) & (np.abs(za - zb) <= tol)
    k = np.flatnonzero(ok)
    if len(k) == 0:
        return ok
    g = gap[k]
    line = np.repeat(np.arange(len(k)), g)
    # the positions x0 + 1 .. x1 - 1 of each kept line, one after the other
    offs = np.arange(int(g.sum())) - np.repeat(np.cumsum(g) - g, g)
    z = img[y[k][line], x0[k][line] + 1 + offs]
    with np.errstate(invalid="ignore"):
        blocked = np.isfinite(z) & ~(z < (near[k] - tol[k])[line])
    ok[k] = np.bincount(line, weights=blocked, minlength=len(k)) == 0
    return ok


def _pair_faces(depth: np.ndarray, ends_a: tuple[np.ndarray, np.ndarray, np.ndarray],
                ends_b: tuple[np.ndarray, np.ndarray, np.ndarray], by_column: bool,
                jump_m: float, gap_px: float, cfg: OcclusionConfig) -> bool:
    la, fa, ta = ends_a
    lb, fb, tb = ends_b
    common, ia, ib = np.intersect1d(la, lb, assume_unique=True, return_indices=True)
    if len(common) < cfg.min_rows:
        return False
    # which piece comes first along the lines: the one whose middle does, on most lines
    a_first = np.median((fa[ia] + ta[ia]) - (fb[ib] + tb[ib])) < 0
    if a_first:
        faces = _faces(depth, common, ta[ia], fb[ib], by_column, jump_m, gap_px)
    else:
        faces = _faces(depth, common, tb[ib], fa[ia], by_column, jump_m, gap_px)
    n = int(np.count_nonzero(faces))
    return n >= cfg.min_rows and n >= cfg.min_row_fraction * len(common)


def occluded_pieces(clusters: list[np.ndarray], points: np.ndarray, depth: np.ndarray,
                    focal_px: float, jump_m: float, support_z: np.ndarray,
                    config: OcclusionConfig | None = None) -> np.ndarray:
    """A group label per cluster (the smallest cluster index of its group): clusters
    (flat pixel indices into the ``(H, W)`` ``depth``, metres, NaN where unread) that are
    pieces of one occluded surface share it (the module docstring's test, joined
    transitively). ``points`` are the ``(H * W, 3)`` points (``z`` up), ``support_z`` the
    table's height under each cluster, ``focal_px`` the camera's focal length (pixels)."""
    cfg = config or OcclusionConfig()
    n = len(clusters)
    if n < 2:
        return np.arange(n, dtype=np.int64)
    w = depth.shape[1]
    use = np.array([i for i, c in enumerate(clusters) if len(c) >= cfg.min_piece_points],
                   dtype=np.int64)
    if len(use) < 2:
        return np.arange(n, dtype=np.int64)
    flat = depth.reshape(-1)
    # first the pieces' boxes in the image and their nearest depth (of a regular
    # sample): the pairs that could face each other
    img = np.empty((len(use), 5))
    for k, i in enumerate(use.tolist()):
        c = clusters[i]
        xs = c % w
        img[k] = (c.min() // w, c.max() // w, xs.min(), xs.max(),
                  float(np.min(flat[c[::-(-len(c) // _DEPTH_SAMPLE)]])))
    ia, ib = np.triu_indices(len(use), 1)
    zmin = np.maximum(np.minimum(img[ia, 4], img[ib, 4]), 1e-6)
    reach = cfg.max_gap_m * focal_px / zmin + 1  # the widest gap, in pixels
    shared_rows = np.minimum(img[ia, 1], img[ib, 1]) - np.maximum(img[ia, 0], img[ib, 0])
    shared_cols = np.minimum(img[ia, 3], img[ib, 3]) - np.maximum(img[ia, 2], img[ib, 2])
    apart_x = np.maximum(img[ib, 2] - img[ia, 3], img[ia, 2] - img[ib, 3])
    apart_y = np.maximum(img[ib, 0] - img[ia, 1], img[ia, 0] - img[ib, 1])
    near = (((shared_rows >= cfg.min_rows - 1) & (apart_x <= reach))
            | ((shared_cols >= cfg.min_rows - 1) & (apart_y <= reach)))
    if not near.any():
        return np.arange(n, dtype=np.int64)
    ia, ib, reach = ia[near], ib[near], reach[near]
    # then, of those pieces only, the top above the table and the footprint
    stats = np.full((len(use), 5), np.nan)
    for k in np.unique(np.concatenate([ia, ib])).tolist():
        i = int(use[k])
        c = clusters[i]
        p = sample_points(points, c, _STAT_PIXELS)
        z = p[:, 2]
        q = round(0.95 * (len(z) - 1))
        stats[k, 0] = float(np.partition(z, q)[q]) - float(support_z[i])
        lo, hi = column_range(p[:, :2])
        stats[k, 1:3] = lo
        stats[k, 3:5] = hi
    near = np.abs(stats[ia, 0] - stats[ib, 0]) <= cfg.max_top_step_m
    # farther apart on the table than anything can hide: no pair
    gap = np.maximum(stats[ib, 1:3] - stats[ia, 3:5], stats[ia, 1:3] - stats[ib, 3:5])
    near &= np.all(gap <= cfg.max_gap_m, axis=1)
    ends: dict[tuple[int, bool], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    u: list[int] = []
    v: list[int] = []
    for ka, kb, gap_px in zip(ia[near].tolist(), ib[near].tolist(), reach[near].tolist(),
                              strict=True):
        a, b = int(use[ka]), int(use[kb])
        for by_column in (False, True):
            for i in (a, b):
                if (i, by_column) not in ends:
                    ends[(i, by_column)] = _run_ends(clusters[i], w, by_column)
            if _pair_faces(depth, ends[(a, by_column)], ends[(b, by_column)], by_column,
                           jump_m, gap_px, cfg):
                u.append(a)
                v.append(b)
                break
    return connected_components(n, np.asarray(u, dtype=np.int64), np.asarray(v, dtype=np.int64))
