"""The table: the largest horizontal plane of the cloud, its extent and the points above it.

:func:`find_table` runs a seeded RANSAC plane segmentation (``PerceptionConfig.ransac``:
numpy, or open3d's ``segment_plane`` seeded with ``o3d.utility.random.seed``; both
deterministic) on a regular subsample of the valid points, takes the
planes largest first and keeps the first one that is horizontal: its normal within
``PerceptionConfig.plane_max_tilt_deg`` of the up direction (``base_link`` z when the
camera pose is known; the camera's up, optical -y, within ``unposed_tilt_deg`` when it is
not) and, with a pose, at a table's height above the floor (``table_height_range_m``).
The plane is refined by a least-squares fit of all its inliers; its extent is the convex
hull of the inliers in the main connected regions of the image (so that a coplanar
surface far away does not widen the table).

:func:`table_frame` gives the frame perception uses when no camera pose is known: z up
along the table normal, x away from the sensor (the optical axis projected on the
table), origin below the camera on the table plane.

:func:`above_table` selects the points above the table, inside its extent.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from pipeline.perception.frame import PerceptionConfig, PerceptionError, Rejection, TablePlane
from pipeline.perception.geometry import column_mean, column_range, finite_rows

__all__ = ["PLANE_FITTERS", "TableResult", "above_table", "find_table", "hull_xy",
           "inside_hull", "plane_heights", "table_frame"]

_RANSAC_SAMPLE = 2000
"""At most this many points (a regular subsample) go into RANSAC."""
_RANSAC_BLOCK = 64
"""RANSAC hypotheses scored at once (one matrix product)."""
_MIN_REGION = 0.01
"""Table regions (connected in the image) smaller than this fraction of the largest are
not part of the table's extent."""
_REFINE_SAMPLE = 80000
"""At most this many points of an unorganised cloud go into the plane's refinement."""


@dataclass(frozen=True, slots=True, eq=False)
class TableResult:
    """The table found (or ``None``), its inlier mask over the input points, and the
    planes rejected on the way with their reasons."""

    plane: TablePlane | None
    inliers: np.ndarray
    rejections: tuple[Rejection, ...]
    reason: str = ""


def plane_heights(points: np.ndarray, plane: TablePlane) -> np.ndarray:
    """Signed height of each point (N, 3) above the plane (metres, NaN stays NaN)."""
    n = np.asarray(plane.normal, dtype=np.float32)
    return np.asarray(points, dtype=np.float32) @ n + np.float32(plane.offset)


def _fit_plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane: the normal is the covariance's least eigenvector."""
    p = points.astype(np.float64)
    c = column_mean(p)
    q = p - c
    _, vecs = np.linalg.eigh(q.T @ q)
    n = vecs[:, 0]
    return n, float(-n @ c)


def _ransac_open3d(points: np.ndarray, distance: float, iterations: int, seed: int,
                   confidence: float = 0.999) -> tuple[np.ndarray, np.ndarray]:
    """open3d's ``segment_plane`` seeded with ``o3d.utility.random.seed``."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    o3d.utility.random.seed(seed)
    model, inl = pcd.segment_plane(distance, 3, iterations, probability=confidence)
    return np.asarray(model, dtype=np.float64), np.asarray(inl, dtype=np.int64)


def _needed_iterations(inlier_fraction: float, confidence: float) -> float:
    """RANSAC's number of draws of three points after which an all-inlier draw has been
    made with probability ``confidence``, for the given inlier fraction."""
    w3 = min(max(inlier_fraction, 0.0), 1.0) ** 3
    if w3 <= 0.0:
        return float("inf")
    if w3 >= 1.0:
        return 1.0
    return float(np.log(1.0 - confidence) / np.log(1.0 - w3))


def _ransac_numpy(points: np.ndarray, distance: float, iterations: int, seed: int,
                  confidence: float = 0.999) -> tuple[np.ndarray, np.ndarray]:
    """The same RANSAC in numpy, single-threaded: at most ``iterations`` planes through
    three random points (``numpy.random.default_rng(seed)``), scored by inlier count in
    blocks of hypotheses; the first best wins. It stops after the block where the best
    plane's inlier fraction ``w`` makes an all-inlier draw certain to ``confidence``
    (``log(1 - confidence) / log(1 - w^3)`` draws: the standard adaptive RANSAC)."""
    rng = np.random.default_rng(seed)
    n_pts = len(points)
    tri = rng.integers(0, n_pts, size=(iterations, 3))
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    normal = np.cross(b - a, c - a)
    norm = np.linalg.norm(normal, axis=1)
    ok = norm > 1e-12
    normal = normal[ok] / norm[ok, None]
    offset = -np.sum(normal * a[ok], axis=1)
    if len(normal) == 0:
        return np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0, dtype=np.int64)
    p32t = np.ascontiguousarray(points.T, dtype=np.float32)
    best, best_count = 0, -1
    for start in range(0, len(normal), _RANSAC_BLOCK):
        nb = normal[start:start + _RANSAC_BLOCK].astype(np.float32)
        ob = offset[start:start + _RANSAC_BLOCK].astype(np.float32)
        res = nb @ p32t  # a hypothesis per row: its distances are contiguous
        res += ob[:, None]
        np.abs(res, out=res)
        # the inliers of each hypothesis counted as bytes in int32 (no int64 copy)
        counts = np.add.reduce((res <= distance).view(np.uint8), axis=1, dtype=np.int32)
        k = int(np.argmax(counts))
        if counts[k] > best_count:
            best, best_count = start + k, int(counts[k])
        if start + _RANSAC_BLOCK >= _needed_iterations(best_count / n_pts, confidence):
            break  # the standard adaptive stop: a better plane is unlikely to be missed
    inl = np.flatnonzero(np.abs(points @ normal[best] + offset[best]) <= distance)
    return np.array([*normal[best], offset[best]]), inl


PLANE_FITTERS: dict[str, Callable[[np.ndarray, float, int, int, float],
                                  tuple[np.ndarray, np.ndarray]]] = {
    "numpy": _ransac_numpy,
    "open3d": _ransac_open3d,
}
"""RANSAC plane fitters by name (``PerceptionConfig.ransac``): ``(points (M, 3), inlier
distance, iterations, seed, confidence) -> (plane (a, b, c, d), inlier indices)``."""


def find_table(points: np.ndarray, config: PerceptionConfig, *, up: tuple[float, float, float],
               max_tilt_deg: float, height_range: tuple[float, float] | None = None,
               image_shape: tuple[int, int] | None = None,
               refine_stride: int = 2) -> TableResult:
    """The table in ``points`` (N, 3; NaN rows are missing readings).

    ``up`` is the unit up direction of the points' frame; ``height_range`` (metres along
    ``up``) bounds where a table can be; ``image_shape`` (H, W) tells that the points are
    an organised cloud in row-major order (the extent then uses image connectivity);
    the refinement of an organised cloud uses every ``refine_stride``-th row and column
    (1: the caller subsampled it already).
    """
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    finite = finite_rows(pts)
    idx_all = np.flatnonzero(finite)
    empty = np.zeros(len(pts), dtype=bool)
    if len(idx_all) < config.plane_min_points:
        return TableResult(None, empty, (), f"only {len(idx_all)} valid points (a table needs "
                           f"at least {config.plane_min_points})")
    step = max(1, len(idx_all) // _RANSAC_SAMPLE)
    sample = idx_all[::step]
    upv = np.asarray(up, dtype=np.float64)
    upv /= np.linalg.norm(upv)
    cos_max = np.cos(np.radians(max_tilt_deg))
    rejections: list[Rejection] = []
    remaining = sample
    for k in range(config.plane_max_candidates):
        min_sample = max(3, config.plane_min_points // step)
        if len(remaining) < min_sample:
            break
        try:
            fit = PLANE_FITTERS[config.ransac]
        except KeyError as err:
            raise PerceptionError(f"unknown RANSAC implementation {config.ransac!r} (known: "
                                  f"{', '.join(PLANE_FITTERS)})") from err
        model, inl = fit(pts[remaining].astype(np.float64), config.plane_distance_m,
                         config.plane_iterations, config.seed + k,
                         config.plane_confidence)
        if len(inl) < min_sample:
            rejections.append(Rejection("table", f"plane {k + 1}", f"{len(inl) * step} "
                                        f"points, fewer than {config.plane_min_points}"))
            break
        n = np.asarray(model[:3], dtype=np.float64)
        d = float(model[3])
        norm = float(np.linalg.norm(n))
        n, d = n / norm, d / norm
        if n @ upv < 0:
            n, d = -n, -d
        tilt = float(np.degrees(np.arccos(np.clip(n @ upv, -1, 1))))
        height = -d  # height of the plane along n at the frame's origin
        if n @ upv < cos_max:
            rejections.append(Rejection("table", f"plane {k + 1}",
                                        f"tilted {tilt:.1f} deg from up (limit "
                                        f"{max_tilt_deg:g} deg)"))
        elif height_range is not None and not height_range[0] <= height <= height_range[1]:
            rejections.append(Rejection("table", f"plane {k + 1}",
                                        f"at height {height:.2f} m (a table is "
                                        f"{height_range[0]:g}-{height_range[1]:g} m high)"))
        else:
            plane, mask = _refine(pts, finite, n, d, tilt, config, upv, image_shape,
                                  refine_stride)
            if plane is not None:
                return TableResult(plane, mask, tuple(rejections))
            rejections.append(Rejection("table", f"plane {k + 1}", "too few inliers after "
                                        "refinement"))
        keep = np.ones(len(remaining), dtype=bool)
        keep[inl] = False
        remaining = remaining[keep]
    reason = "no horizontal plane found"
    if rejections:
        reason += " (" + "; ".join(r.reason for r in rejections) + ")"
    return TableResult(None, empty, tuple(rejections), reason)


def _refine(pts: np.ndarray, finite: np.ndarray, n: np.ndarray, d: float, tilt: float,
            config: PerceptionConfig, upv: np.ndarray, image_shape: tuple[int, int] | None,
            stride: int = 2) -> tuple[TablePlane | None, np.ndarray]:
    # the fit and the extent use every second row and column (an organised cloud) or at
    # most _REFINE_SAMPLE points: plenty for a plane, four times cheaper
    organised = image_shape is not None and len(pts) == image_shape[0] * image_shape[1]
    sub_shape: tuple[int, int] | None = None
    if organised and stride == 1:
        sp, sub_shape = pts, image_shape  # NaN rows stay outside every plane
    else:
        if organised and image_shape is not None:
            grid = np.arange(len(pts)).reshape(image_shape)[::stride, ::stride]
            sub_shape = (grid.shape[0], grid.shape[1])
            sub = grid.reshape(-1)
        else:
            sub = np.arange(0, len(pts), max(1, len(pts) // _REFINE_SAMPLE))
        sp = np.where(finite[sub, None], pts[sub], np.float32(np.nan))
    mask = np.zeros(len(sp), dtype=bool)
    for _ in range(2):  # least-squares refit on every inlier, then the final inliers
        mask = _near_plane(sp, n, d, config.plane_distance_m)
        if np.count_nonzero(mask) * len(pts) / len(sp) < config.plane_min_points:
            return None, np.zeros(len(pts), dtype=bool)
        mask = _main_regions(mask, sub_shape)
        sel = np.flatnonzero(mask)
        n2, d2 = _fit_plane(sp[sel[::max(1, len(sel) // _FIT_SAMPLE)]])
        if n2 @ upv < 0:
            n2, d2 = -n2, -d2
        n, d = n2, d2
    tilt = float(np.degrees(np.arccos(np.clip(n @ upv, -1, 1))))
    inl = sp[_row_ends(mask, sub_shape)] if sub_shape is not None else sp[mask]
    lo, hi = column_range(inl)
    hull = hull_xy(inl)
    if sp is pts:
        full = _main_regions(_near_plane(pts, n, d, config.plane_distance_m), image_shape)
    else:
        full = _main_regions(_near_plane(pts, n, d, config.plane_distance_m) & finite,
                             image_shape)
    plane = TablePlane(normal=(float(n[0]), float(n[1]), float(n[2])), offset=float(d),
                       extent_min=(float(lo[0]), float(lo[1]), float(lo[2])),
                       extent_max=(float(hi[0]), float(hi[1]), float(hi[2])),
                       inliers=int(np.count_nonzero(full)), tilt_deg=tilt, hull=hull)
    return plane, full


_FIT_SAMPLE = 5000
"""At most this many inliers (a regular subsample) go into the least-squares refit."""


def _near_plane(points: np.ndarray, n: np.ndarray, d: float, distance: float) -> np.ndarray:
    """Which points (N, 3) are within ``distance`` of the plane ``n . p + d = 0`` (NaN
    rows are not), column by column in float32."""
    p = np.asarray(points, dtype=np.float32)
    h = p[:, 0] * np.float32(n[0])
    t = p[:, 1] * np.float32(n[1])
    h += t
    np.multiply(p[:, 2], np.float32(n[2]), out=t)
    h += t
    h += np.float32(d)
    with np.errstate(invalid="ignore"):
        return np.abs(h, out=h) <= distance


def _row_ends(mask: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Flat indices of the first and the last inlier of each image row of ``mask``. A row
    of an image of a plane is a straight line on it, so these hold the extremes of every
    linear function of the inliers (their extent and their convex hull)."""
    img = mask.reshape(shape)
    rows = np.flatnonzero(img.any(axis=1))
    first = np.argmax(img[rows], axis=1)
    last = shape[1] - 1 - np.argmax(img[rows, ::-1], axis=1)
    return np.concatenate([rows * shape[1] + first, rows * shape[1] + last])


def _main_regions(mask: np.ndarray, image_shape: tuple[int, int] | None) -> np.ndarray:
    """The inliers in the image regions at least ``_MIN_REGION`` the size of the largest
    one (objects standing in front cut the table's image into regions; specks of
    coplanar clutter are dropped)."""
    if image_shape is None or mask.size != image_shape[0] * image_shape[1]:
        return mask
    img = cv2.morphologyEx(mask.reshape(image_shape).view(np.uint8), cv2.MORPH_CLOSE,
                           _CLOSE_KERNEL)
    # the labels alone and their areas by one count (OpenCV's statistics cost three
    # times the labelling)
    n, lab = cv2.connectedComponents(img, connectivity=8, ltype=cv2.CV_32S)
    if n <= 1:
        return mask
    if n == 2:  # one region: the closing only adds pixels, every inlier is in it
        return mask
    small = n <= 256 and lab.size < 1 << 24  # labels as bytes: histogram, lookup table
    lab8 = lab.astype(np.uint8) if small else None
    if lab8 is not None:
        areas = cv2.calcHist([lab8], [0], None, [256], [0, 256]).reshape(-1)[1:n].astype(
            np.int64)  # exact counts (float32 holds integers up to 2**24)
    else:
        areas = np.bincount(lab.reshape(-1), minlength=n)[1:]
    keep = np.zeros(n, dtype=bool)
    keep[1:] = areas >= _MIN_REGION * areas.max()
    if keep[1:].all():
        return mask
    if lab8 is not None:
        lut = np.zeros(256, dtype=np.uint8)
        lut[:n] = keep
        return mask & cv2.LUT(lab8, lut).reshape(-1).view(bool)
    return mask & keep[lab.reshape(-1)]


_CLOSE_KERNEL = np.ones((5, 5), np.uint8)
"""The closing of the table's inlier image (5x5 pixels) before its regions are labelled."""


def hull_xy(points: np.ndarray) -> np.ndarray:
    """The table's outline (K, 2) from its inliers' x-y coordinates: the smallest
    rectangle around them (``cv2.minAreaRect``). Objects on the table hide its far corners
    from the sensor, so the inliers' own convex hull cuts the corners off; table tops are
    rectangles far more often than not (a round one gains its bounding square's corners)."""
    xy = np.ascontiguousarray(points[:, :2], dtype=np.float32)
    if len(xy) < 3:
        return xy.astype(np.float64)
    rect = cv2.minAreaRect(_hull_candidates(xy).reshape(-1, 1, 2))
    return cv2.boxPoints(rect).astype(np.float64)


_HULL_FILTER_MIN = 1000
"""Point sets larger than this are thinned to their hull candidates before
``cv2.minAreaRect`` (:func:`_hull_candidates`)."""


def _hull_candidates(xy: np.ndarray) -> np.ndarray:
    """The points of ``xy`` (N, 2) float32 that can be corners of their convex hull: those
    not strictly inside the octagon of their extremes along x, y, x + y and x - y
    (Akl-Toussaint), kept in their order. The hull, and so OpenCV's rectangle around it,
    is that of all the points; the octagon is shrunk by a margin far above the rounding
    of the tests, so only points well inside are dropped."""
    if len(xy) <= _HULL_FILTER_MIN:
        return xy
    x, y = xy[:, 0].astype(np.float64), xy[:, 1].astype(np.float64)
    dirs = ((1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (-1.0, 0.0), (-1.0, -1.0),
            (0.0, -1.0), (1.0, -1.0))
    corners = []
    for dx, dy in dirs:
        k = int(np.argmax(dx * x + dy * y))
        corners.append((x[k], y[k]))
    c = np.array(corners)
    span = float(max(x.max() - x.min(), y.max() - y.min(), 1e-9))
    eps = 1e-6 * span
    # inside the (convex, counter-clockwise) octagon by more than eps from every edge
    inside = np.ones(len(xy), dtype=bool)
    for i in range(len(c)):
        a, b = c[i], c[(i + 1) % len(c)]
        e = b - a
        length = float(np.hypot(e[0], e[1]))
        if length <= eps:
            continue
        inside &= (e[0] * (y - a[1]) - e[1] * (x - a[0])) / length > eps
    if inside.all():  # degenerate octagon
        return xy
    return xy[~inside]


def above_table(points: np.ndarray, plane: TablePlane, config: PerceptionConfig,
                ) -> tuple[np.ndarray, np.ndarray]:
    """``(mask, heights)``: which points (N, 3) are object candidates (between
    ``min_height_m`` and ``max_height_m`` above the plane and, seen from above, inside the
    table's hull grown by ``table_margin_m``), and every point's height above the plane."""
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    h = plane_heights(pts, plane)
    with np.errstate(invalid="ignore"):
        mask = (h >= config.min_height_m) & (h <= config.max_height_m)
    if len(plane.hull) >= 3 and mask.any():
        idx = np.flatnonzero(mask)
        mask[idx[~inside_hull(pts[idx], plane.hull, config.table_margin_m)]] = False
    return mask, h


def inside_hull(points: np.ndarray, hull: np.ndarray, margin_m: float) -> np.ndarray:
    """``(N,)`` bool: which points (N, >= 2), seen from above, are inside the convex
    ``hull`` (K, 2; either orientation) grown by ``margin_m`` (all of them when the hull
    has fewer than three corners)."""
    p = np.asarray(points)
    inside = np.ones(len(p), dtype=bool)
    if len(hull) < 3:
        return inside
    x, y = p[:, 0].astype(np.float64), p[:, 1].astype(np.float64)  # contiguous columns
    a = hull
    b = np.roll(hull, -1, axis=0)
    edge = b - a
    length = np.maximum(np.linalg.norm(edge, axis=1), 1e-12)
    area2 = np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
    sign = 1.0 if area2 >= 0 else -1.0
    cross, t = np.empty_like(x), np.empty_like(x)
    for k in range(len(a)):  # sign * (e0 (y - a1) - e1 (x - a0)) / |e| >= -margin, in place
        np.subtract(y, a[k, 1], out=cross)
        cross *= edge[k, 0]
        np.subtract(x, a[k, 0], out=t)
        t *= edge[k, 1]
        cross -= t
        cross *= sign
        cross /= length[k]
        inside &= cross >= -margin_m
    return inside


def table_frame(plane: TablePlane) -> np.ndarray:
    """The pose (4x4, camera -> table frame) of the frame derived from the table plane
    found in camera coordinates: z along the plane normal (up), x the optical axis
    projected on the plane (away from the sensor), y = z x x, origin the camera's foot on
    the plane. The table is then at height 0 and REP 103 conventions hold."""
    z = np.asarray(plane.normal, dtype=np.float64)
    optical = np.array([0.0, 0.0, 1.0])
    x = optical - (optical @ z) * z
    if np.linalg.norm(x) < 1e-6:  # looking straight down: image up is forward
        x = np.array([0.0, -1.0, 0.0]) - z[1] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    rot = np.stack([x, y, z])  # rows: the new axes in camera coordinates
    origin = -plane.offset * z  # the camera's foot on the plane (camera at 0)
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = -rot @ origin
    return pose
