"""Camera geometry: back-projection into ``base_link``, projection, the aligned RGB-D image.

Pure, numpy-vectorised functions of arrays and :class:`~pipeline.perception.frame.
PinholeCamera` records:

- :func:`back_project`: a depth image (metres along the optical axis) to an organised
  ``(H, W, 3)`` cloud in the camera frame or, with a pose, in ``base_link``;
- :func:`project`: points in ``base_link`` to pixel coordinates of a posed camera;
- :func:`zbuffer`: the nearest point per pixel of a camera (which points it sees);
- :func:`register_image`: the paper's aligned RGB-D image, the colour of another camera
  (the 1394) sampled at every Kinect point that camera sees (z-buffer: a point hidden
  behind a nearer one takes no colour);
- :func:`splat_mask`: the pixels of another camera covered by a set of points, with
  occlusion by the other points.

Camera frames are optical (z forward, x right, y down); poses are 4x4 camera -> base.
Distortion coefficients of the cameras are ignored (the Kinect's registered images are
rectified; the 1394 camera is calibrated without distortion in the recordings).
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from pipeline.perception.frame import PerceptionError, PinholeCamera

__all__ = [
    "STAT_POINTS",
    "back_project",
    "back_project_grid",
    "back_project_pixels",
    "column_mean",
    "column_percentiles",
    "column_range",
    "finite_rows",
    "invert_pose",
    "pixel_rays",
    "plane_in_camera",
    "project",
    "put_rows",
    "register_image",
    "sample_points",
    "sorted_columns",
    "sorted_percentiles",
    "splat_mask",
    "splat_pixels",
    "take_rows",
    "transform_points",
    "turned",
    "valid_depth",
    "view_heading",
    "zbuffer",
]


def take_rows(points: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``points[idx]`` for the rows of a C-contiguous ``(N, K)`` array, each row moved
    as one item (a void view): two to three times faster than numpy's row indexing."""
    p = np.asarray(points)
    if p.ndim != 2 or not p.flags.c_contiguous or p.shape[1] == 0:
        return p[idx]
    row = np.dtype((np.void, p.shape[1] * p.itemsize))
    return p.view(row).reshape(-1)[idx].view(p.dtype).reshape(-1, p.shape[1])


STAT_POINTS = 4000
"""The statistics of a region (percentiles, means) use a regular subsample of at most this
many of its points (:func:`sample_points`; its pixels are in raster order, so the
subsample covers all of it)."""


def sample_points(points: np.ndarray, idx: np.ndarray, limit: int = STAT_POINTS,
                  ) -> np.ndarray:
    """``points[idx]``, or a regular subsample of at most ``limit`` of them."""
    n = len(idx)
    return take_rows(points, idx if n <= limit else idx[::-(-n // limit)])


def put_rows(points: np.ndarray, idx: np.ndarray, values: np.ndarray) -> None:
    """``points[idx] = values`` for the rows of a C-contiguous ``(N, K)`` array (each row
    moved as one item, as :func:`take_rows`)."""
    v = np.ascontiguousarray(values, dtype=points.dtype)
    if points.ndim != 2 or not points.flags.c_contiguous or points.shape[1] == 0 \
            or v.shape != (len(v), points.shape[1]):
        points[idx] = values
        return
    row = np.dtype((np.void, points.shape[1] * points.itemsize))
    points.view(row).reshape(-1)[idx] = v.view(row).reshape(-1)


def finite_rows(points: np.ndarray) -> np.ndarray:
    """``(N,)`` bool: the rows of ``points`` (N, 3) whose three coordinates are finite
    (column by column: several times faster than ``np.all(..., axis=1)``)."""
    p = np.asarray(points).reshape(-1, 3)
    return np.isfinite(p[:, 0]) & np.isfinite(p[:, 1]) & np.isfinite(p[:, 2])


def column_range(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(min, max)`` per column of ``points`` (N, K), column by column (the reduction
    along the rows of a narrow array is several times slower); the dtype is kept."""
    p = np.asarray(points)
    lo = np.array([p[:, k].min() for k in range(p.shape[1])], dtype=p.dtype)
    hi = np.array([p[:, k].max() for k in range(p.shape[1])], dtype=p.dtype)
    return lo, hi


def column_mean(points: np.ndarray) -> np.ndarray:
    """``np.mean(points, axis=0)`` of ``points`` (N, K), bit for bit (numpy sums the rows
    of a C-contiguous array with K >= 2 in order, as a running sum does; float dtypes keep
    theirs; one column is summed pairwise), by one running sum down the rows: faster on
    narrow arrays."""
    p = np.asarray(points)
    if p.ndim != 2 or len(p) == 0 or p.shape[1] < 2 or not p.flags.c_contiguous \
            or p.dtype not in (np.float32, np.float64):
        return np.asarray(np.mean(p, axis=0))
    s = np.cumsum(p, axis=0)[-1]  # a running sum per column, in the array's dtype
    return np.true_divide(s, len(p), out=s, casting="unsafe")


def column_percentiles(points: np.ndarray, q: tuple[float, ...] | list[float],
                       ) -> np.ndarray:
    """``(len(q), K)`` float64: the ``q`` percentiles (0-100) of each column of ``points``
    (N, K), as :func:`numpy.percentile` computes them (linear interpolation), from one sort
    of the transposed columns (several times faster than ``percentile(axis=0)``)."""
    return sorted_percentiles(sorted_columns(points), q)


def sorted_columns(points: np.ndarray) -> np.ndarray:
    """``(K, N)`` float64: each column of ``points`` (N, K) sorted (what
    :func:`sorted_percentiles` reads; one sort serves any number of percentiles)."""
    return np.sort(np.asarray(points).T, axis=1).astype(np.float64)


def sorted_percentiles(cols: np.ndarray, q: tuple[float, ...] | list[float]) -> np.ndarray:
    """:func:`column_percentiles` of the points whose :func:`sorted_columns` are ``cols``."""
    n = cols.shape[1]
    pos = np.asarray(q, dtype=np.float64) / 100.0 * (n - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, n - 1)
    frac = pos - lo
    a, b = cols[:, lo], cols[:, hi]
    return (a + (b - a) * frac).T


def valid_depth(depth_m: np.ndarray, min_m: float, max_m: float) -> np.ndarray:
    """``(H, W)`` bool: finite readings within ``[min_m, max_m]`` (0 and NaN are missing)."""
    d = np.asarray(depth_m)
    with np.errstate(invalid="ignore"):
        return np.isfinite(d) & (d >= min_m) & (d <= max_m)


def back_project(depth_m: np.ndarray, camera: PinholeCamera,
                 pose: np.ndarray | None = None) -> np.ndarray:
    """The organised cloud ``(H, W, 3)`` float32 of a depth image: pixel ``(u, v)`` at depth
    ``z`` is ``((u - cx) z / fx, (v - cy) z / fy, z)`` in the camera frame, mapped by
    ``pose`` (camera -> base, 4x4) when given. Missing readings give NaN."""
    d = np.asarray(depth_m, dtype=np.float32)
    if d.shape != camera.shape:
        raise PerceptionError(
            f"depth image is {d.shape[1] if d.ndim > 1 else '?'}x{d.shape[0]} but the "
            f"calibration is {camera.width}x{camera.height}")
    z = np.where(np.isfinite(d) & (d > 0), d, np.float32(np.nan))
    u = (np.arange(camera.width, dtype=np.float32) - np.float32(camera.cx)) / np.float32(
        camera.fx)
    v = (np.arange(camera.height, dtype=np.float32) - np.float32(camera.cy)) / np.float32(
        camera.fy)
    cloud = np.empty((*d.shape, 3), dtype=np.float32)
    cloud[..., 0] = u[None, :] * z
    cloud[..., 1] = v[:, None] * z
    cloud[..., 2] = z
    if pose is not None:
        cloud = transform_points(cloud.reshape(-1, 3), pose).reshape(cloud.shape)
    return cloud


@lru_cache(maxsize=8)
def pixel_rays(camera: PinholeCamera) -> tuple[np.ndarray, np.ndarray]:
    """``(rx (W,), ry (H,))`` float32: the ray of pixel ``(u, v)`` is ``(rx[u], ry[v], 1)``
    (``(u - cx) / fx``, ``(v - cy) / fy``), computed once per camera (read-only)."""
    rx = (np.arange(camera.width, dtype=np.float32) - np.float32(camera.cx)) / np.float32(
        camera.fx)
    ry = (np.arange(camera.height, dtype=np.float32) - np.float32(camera.cy)) / np.float32(
        camera.fy)
    rx.flags.writeable = False
    ry.flags.writeable = False
    return rx, ry


def back_project_grid(depth_m: np.ndarray, camera: PinholeCamera, stride: int,
                      pose: np.ndarray | None = None) -> np.ndarray:
    """The points ``(h * w, 3)`` float32 of ``depth_m`` (h, w), every ``stride``-th row
    and column of the camera's depth image (``depth[::stride, ::stride]``), mapped by
    ``pose``; each coordinate is ``z (a[u] + b[v] + c) + t``, the pose folded into the
    rays (three broadcast sums, no per-point matrix product).

    The array is column-major (a transposed ``(3, h * w)`` array): each coordinate is
    contiguous, so the table's per-coordinate passes over it read memory in order."""
    d = np.asarray(depth_m, dtype=np.float32)
    rx, ry = pixel_rays(camera)
    rx, ry = rx[::stride][:d.shape[1]], ry[::stride][:d.shape[0]]
    m = np.eye(4) if pose is None else np.asarray(pose, dtype=np.float64)
    out = np.empty((3, *d.shape), dtype=np.float32)
    for k in range(3):
        r = m[k, :3].astype(np.float32)
        ray = rx[None, :] * r[0] + (ry[:, None] * r[1] + r[2])
        np.multiply(ray, d, out=out[k])
        out[k] += np.float32(m[k, 3])
    return out.reshape(3, -1).T


def back_project_pixels(depth_m: np.ndarray, pixels: np.ndarray, camera: PinholeCamera,
                        pose: np.ndarray | None = None) -> np.ndarray:
    """The points ``(K, 3)`` float32 of the pixels ``pixels`` (flat indices into the
    ``(H, W)`` ``depth_m``) only, as :func:`back_project` gives them."""
    pix = np.asarray(pixels, dtype=np.int64)
    rx, ry = pixel_rays(camera)
    z = np.asarray(depth_m, dtype=np.float32).reshape(-1)[pix]
    v = pix // camera.width
    u = pix - v * camera.width
    x, y = rx[u] * z, ry[v] * z
    out = np.empty((len(pix), 3), dtype=np.float32)
    if pose is None:
        out[:, 0], out[:, 1], out[:, 2] = x, y, z
        return out
    # transform_points on the contiguous columns (the same sums in the same order)
    r, t = _pose_parts(pose)
    acc, tmp = np.empty_like(z), np.empty_like(z)
    for k in range(3):  # ((x r0 + y r1) + z r2) + t, in place
        np.multiply(x, r[k, 0], out=acc)
        acc += np.multiply(y, r[k, 1], out=tmp)
        acc += np.multiply(z, r[k, 2], out=tmp)
        acc += t[k]
        out[:, k] = acc
    return out


def _pose_parts(pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation and translation of a 4x4 pose in float32 (checked finite)."""
    m = np.asarray(pose, dtype=np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise PerceptionError(f"a pose must be a finite 4x4 matrix, got shape {m.shape}")
    return m[:3, :3].astype(np.float32), m[:3, 3].astype(np.float32)


def plane_in_camera(normal: tuple[float, float, float] | np.ndarray, offset: float,
                    pose: np.ndarray | None) -> tuple[np.ndarray, float]:
    """A plane ``n . p + d = 0`` of the frame ``pose`` maps the camera into (camera ->
    frame), in camera coordinates: ``(R^T n, n . t + d)``; the signed distance of a point is
    the same in both frames."""
    n = np.asarray(normal, dtype=np.float64)
    if pose is None:
        return n, float(offset)
    m = np.asarray(pose, dtype=np.float64)
    return m[:3, :3].T @ n, float(n @ m[:3, 3] + offset)


def transform_points(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """``points`` (N, 3) mapped by the 4x4 ``pose`` (float32 out)."""
    r, t = _pose_parts(pose)
    p = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    out = np.empty_like(p)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    for k in range(3):  # three fused multiply-adds beat a (N, 3) x (3, 3) BLAS call
        out[:, k] = x * r[k, 0] + y * r[k, 1] + z * r[k, 2] + t[k]
    return out


def invert_pose(pose: np.ndarray) -> np.ndarray:
    """The inverse of a rigid 4x4 pose."""
    m = np.asarray(pose, dtype=np.float64)
    inv = np.eye(4)
    inv[:3, :3] = m[:3, :3].T
    inv[:3, 3] = -m[:3, :3].T @ m[:3, 3]
    return inv


def project(points_base: np.ndarray, camera: PinholeCamera, pose: np.ndarray,
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel coordinates of base-frame points in a camera at ``pose`` (camera -> base):
    ``(u, v, z)`` float arrays, ``z`` the depth along its optical axis (<= 0: behind it)."""
    pc = transform_points(points_base, invert_pose(pose))
    z = pc[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = camera.fx * pc[:, 0] / z + camera.cx
        v = camera.fy * pc[:, 1] / z + camera.cy
    return u, v, z


def _pixel_index(u: np.ndarray, v: np.ndarray, z: np.ndarray, camera: PinholeCamera,
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Flat pixel index of each projected point and which points land in the image."""
    with np.errstate(invalid="ignore"):
        ui = np.floor(u + 0.5)
        vi = np.floor(v + 0.5)
        ok = (np.isfinite(ui) & np.isfinite(vi) & (z > 0) & (ui >= 0) & (vi >= 0)
              & (ui < camera.width) & (vi < camera.height))
    idx = np.zeros(len(u), dtype=np.int64)
    idx[ok] = vi[ok].astype(np.int64) * camera.width + ui[ok].astype(np.int64)
    return idx, ok


def zbuffer(points_base: np.ndarray, camera: PinholeCamera, pose: np.ndarray,
            radius_px: int = 0) -> np.ndarray:
    """``(H, W)`` float32 depth of the nearest point per pixel of the camera (inf: none);
    each point covers the ``(2 radius + 1)^2`` pixels around its projection."""
    u, v, z = project(points_base, camera, pose)
    buf = np.full(camera.width * camera.height, np.inf, dtype=np.float32)
    for dv in range(-radius_px, radius_px + 1):
        for du in range(-radius_px, radius_px + 1):
            idx, ok = _pixel_index(u + du, v + dv, z, camera)
            np.minimum.at(buf, idx[ok], z[ok].astype(np.float32))
    return buf.reshape(camera.shape)


def register_image(points_base: np.ndarray, image: np.ndarray, camera: PinholeCamera,
                   pose: np.ndarray, *, tolerance_m: float = 0.02,
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The colour of ``image`` (from a camera at ``pose``) at each of ``points_base``
    (N, 3; NaN rows allowed): ``(colours (N, 3) uint8, seen (N,) bool)``. A point is seen
    when it projects into the image and is no farther than ``tolerance_m`` behind the
    nearest point on its pixel (the z-buffer of all the points, so a point hidden behind
    a nearer one takes no colour)."""
    pts = np.asarray(points_base, dtype=np.float32).reshape(-1, 3)
    finite = finite_rows(pts)
    u, v, z = project(np.where(finite[:, None], pts, 0), camera, pose)
    idx, ok = _pixel_index(u, v, z, camera)
    ok &= finite
    buf = np.full(camera.width * camera.height, np.inf, dtype=np.float32)
    np.minimum.at(buf, idx[ok], z[ok].astype(np.float32))
    # a point near the z-buffer of its pixel or of a neighbour is seen (sampling gaps of
    # the lower-resolution cloud leave holes in the buffer)
    near = _min3(buf.reshape(camera.shape)).reshape(-1)
    seen = ok & (z <= near[idx] + tolerance_m)
    colours = np.zeros((len(pts), 3), dtype=np.uint8)
    flat = np.asarray(image).reshape(-1, 3)
    colours[seen] = flat[idx[seen]]
    return colours, seen


def _min3(a: np.ndarray) -> np.ndarray:
    """3x3 minimum filter (erosion) of a float image, inf-padded."""
    return cv2.erode(a.astype(np.float32), np.ones((3, 3), np.uint8),
                     borderType=cv2.BORDER_CONSTANT, borderValue=np.inf)


def splat_mask(points_base: np.ndarray, labels: np.ndarray, camera: PinholeCamera,
               pose: np.ndarray, *, radius_px: int = 1, values: np.ndarray | None = None,
               ) -> tuple[np.ndarray, np.ndarray | None]:
    """``(labels (H, W) uint16, values (H, W) float32 or None)`` in a camera: each point
    (N, 3) paints its label (N,; 0 = an occluder only) and value on the
    ``(2 radius + 1)^2`` pixels around its projection, the nearest point winning (a
    z-buffer; at equal depths the first offset of the splat, then the later point);
    unpainted pixels get label 0 and value NaN. See :func:`splat_pixels`."""
    pix, lab, val = splat_pixels(points_base, labels, camera, pose, radius_px=radius_px,
                                 values=values)
    best_l = np.zeros(camera.width * camera.height, dtype=np.uint16)
    best_l[pix] = lab
    best_v = None
    if val is not None:
        best_v = np.full(camera.width * camera.height, np.nan, dtype=np.float32)
        best_v[pix] = val
    return (best_l.reshape(camera.shape),
            None if best_v is None else best_v.reshape(camera.shape))


def splat_pixels(points_base: np.ndarray, labels: np.ndarray, camera: PinholeCamera,
                 pose: np.ndarray, *, radius_px: int = 1, values: np.ndarray | None = None,
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The painted pixels of :func:`splat_mask`: ``(pixels, labels, values or None)``,
    the flat indices (ascending) of the pixels some point covers and the label (uint16)
    and value of the nearest one there (no pass over the whole image)."""
    pts = np.asarray(points_base, dtype=np.float32).reshape(-1, 3)
    lab = np.asarray(labels).reshape(-1).astype(np.uint16, copy=False)
    finite = finite_rows(pts)
    every = bool(finite.all())
    if not every:
        pts, lab = pts[finite], lab[finite]
    val = None if values is None else np.asarray(values, dtype=np.float32).reshape(-1)
    if val is not None and not every:
        val = val[finite]
    u, v, z = project(pts, camera, pose)
    w, h, r = camera.width, camera.height, radius_px
    # the nearest pixel of each point once, in integers; the offsets of the splat are
    # integer shifts of it (floor(u + du + 0.5) == floor(u + 0.5) + du for the pixels of
    # an image); points whose splat misses the image are dropped first
    with np.errstate(invalid="ignore"):
        uf, vf = np.floor(u + 0.5), np.floor(v + 0.5)
        near = ((z > 0) & (uf >= -r) & (uf < w + r) & (vf >= -r) & (vf < h + r))
    keep = np.flatnonzero(near)
    ui, vi = uf[keep].astype(np.int64), vf[keep].astype(np.int64)
    z, lab = z[keep].astype(np.float32), lab[keep]
    if val is not None:
        val = val[keep]
    m = len(z)
    passes = (2 * r + 1) ** 2
    pos_bits, pass_bits = max(1, m.bit_length()), max(1, passes.bit_length())
    if m == 0:
        return (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.uint16),
                None if val is None else np.zeros(0, dtype=np.float32))
    if 31 + pass_bits + pos_bits > 63:
        best_l = np.zeros(h * w, dtype=np.uint16)
        best_v = None if val is None else np.full(h * w, np.nan, dtype=np.float32)
        best_z = _splat_loop(ui, vi, z, lab, val, w, h, r, best_l, best_v)
        pix = np.flatnonzero(best_z < np.inf)
        return pix, best_l[pix], None if best_v is None else best_v[pix]
    # one key per (point, offset) holds the z-buffer's rule, so that the minimum key per
    # pixel wins: the nearest point (the bits of a positive float32 keep its order), then
    # the earliest offset, then the later point; only the pixels of the splat's bounding
    # box are touched
    u0, v0 = max(0, int(ui.min()) - r), max(0, int(vi.min()) - r)
    u1, v1 = min(w, int(ui.max()) + r + 1), min(h, int(vi.max()) + r + 1)
    bw = u1 - u0
    zkey = z.view(np.int32).astype(np.int64) << (pass_bits + pos_bits)
    rank = zkey | ((m - 1) - np.arange(m, dtype=np.int64))
    empty = np.iinfo(np.int64).max
    keys = np.full((v1 - v0) * bw, empty, dtype=np.int64)
    inside = (int(ui.min()) >= r and int(vi.min()) >= r and int(ui.max()) + r < w
              and int(vi.max()) + r < h)
    base = (vi - v0) * bw + (ui - u0)
    k = 0
    for dv in range(-r, r + 1):
        v_ok = None if inside else (vi + dv >= 0) & (vi + dv < h)
        for du in range(-r, r + 1):
            if v_ok is None:  # every splat pixel is in the image
                np.minimum.at(keys, base + (dv * bw + du), rank | (k << pos_bits))
            else:
                sel = np.flatnonzero(v_ok & (ui + du >= 0) & (ui + du < w))
                np.minimum.at(keys, base[sel] + (dv * bw + du), rank[sel] | (k << pos_bits))
            k += 1
    hit = np.flatnonzero(keys != empty)
    win = (m - 1) - (keys[hit] & ((1 << pos_bits) - 1))
    pix = hit + (hit // bw) * (w - bw) + (v0 * w + u0)
    return pix, lab[win], None if val is None else val[win]


def _splat_loop(ui: np.ndarray, vi: np.ndarray, z: np.ndarray, lab: np.ndarray,
                val: np.ndarray | None, w: int, h: int, r: int, best_l: np.ndarray,
                best_v: np.ndarray | None) -> np.ndarray:
    """The z-buffer of :func:`splat_mask` as passes over the offsets (for clouds too large
    for its integer keys): points far to near, nearer ones overwrite; the depths painted
    (inf: none)."""
    best_z = np.full(h * w, np.inf, dtype=np.float32)
    order = np.argsort(-z, kind="stable")
    ui, vi, z, lab = ui[order], vi[order], z[order], lab[order]
    if val is not None:
        val = val[order]
    for dv in range(-r, r + 1):
        vv = vi + dv
        v_ok = (vv >= 0) & (vv < h)
        row = vv * w
        for du in range(-r, r + 1):
            uu = ui + du
            sel = np.flatnonzero(v_ok & (uu >= 0) & (uu < w))
            i = row[sel] + uu[sel]
            closer = z[sel] < best_z[i]
            sel, i = sel[closer], i[closer]
            # with repeated indices the last write wins: the nearest point (sorted)
            best_z[i] = z[sel]
            best_l[i] = lab[sel]
            if best_v is not None and val is not None:
                best_v[i] = val[sel]
    return best_z


def view_heading(pose: np.ndarray) -> float:
    """The heading (radians, about z from the frame's x) of a camera's optical axis seen
    from above, for its ``pose`` (camera to frame, 4x4): the direction away from the
    sensor. 0 when the axis points straight down (no heading), or within a microradian of
    the frame's x (a pose's rounding: no rotation is then needed)."""
    x, y = float(pose[0, 2]), float(pose[1, 2])
    h = math.atan2(y, x) if math.hypot(x, y) > 1e-9 else 0.0
    return 0.0 if abs(h) < 1e-6 else h


def turned(points: np.ndarray, heading: float) -> np.ndarray:
    """``points`` (N, >= 2) with x along ``heading`` (radians: away from the sensor) and y
    across it, other columns as they are (float64; the points themselves for 0)."""
    if heading == 0.0:
        return points
    c, s = math.cos(heading), math.sin(heading)
    out = np.array(points, dtype=np.float64)
    out[:, 0] = c * points[:, 0] + s * points[:, 1]
    out[:, 1] = -s * points[:, 0] + c * points[:, 1]
    return out
