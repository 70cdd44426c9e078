"""The geometric stages of one frame, on a shared context (used by the perceiver).

:func:`prepare` validates the bundle, back-projects the valid depth readings and finds
the table (deriving the frame from it when the camera pose is unknown); :func:`segments`
clusters the points above the table and splits clusters at depth discontinuities and at
the height-profile steps of stacks; :func:`object_box` gives an object's box, reaching
down to what it stands on. See :mod:`pipeline.perception.perceiver` for the whole.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import cv2
import numpy as np

from pipeline.kb import KnowledgeBase
from pipeline.perception.frame import (
    PerceptionConfig,
    PerceptionError,
    PerceptionFrame,
    Rejection,
    SensorBundle,
    TablePlane,
)
from pipeline.perception.geometry import (
    back_project,
    column_range,
    transform_points,
    valid_depth,
)
from pipeline.perception.segment import (
    connected_components,
    depth_edge_components,
    euclidean_clusters,
    relabel,
)
from pipeline.perception.split import PartGuess, layer_heights
from pipeline.perception.table import above_table, find_table, hull_xy, table_frame

__all__ = ["MIN_PART_HEIGHT_M", "Context", "Segment", "check_bundle", "empty_frame",
           "fill_dropouts", "fill_dropouts_idx",
           "measured_size", "object_box", "prepare", "segments", "splat_radius",
           "support_height", "tick", "vec3"]

MIN_PART_HEIGHT_M = 0.03
"""A part of a split stack is at least this tall (no object of a table top is flatter)."""


_DEPTH_PART_FRACTION = 0.15
"""A part separated by depth discontinuities holds at least this fraction of its
cluster's points."""


@dataclass(slots=True)
class Segment:
    """One object candidate: indices into the frame's points, what it stands on."""

    idx: np.ndarray
    support_z: float
    split_by: str = ""
    guess: PartGuess | None = None
    box: tuple[np.ndarray, np.ndarray] | None = None
    parent: tuple[np.ndarray, np.ndarray] | None = None


@dataclass(slots=True)
class Context:
    bundle: SensorBundle
    config: PerceptionConfig
    library: Any
    points: np.ndarray  # (N, 3) base/table frame, NaN where invalid
    depth: np.ndarray  # (H, W) metres, NaN where invalid
    pose: np.ndarray
    plane: TablePlane
    rejections: list[Rejection] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    organised: bool = True
    view: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None

    def tick(self, stage: str, t0: float) -> float:
        t = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + (t - t0)
        return t


def empty_frame(bundle: SensorBundle, reason: str, rejections: list[Rejection],
           plane: TablePlane | None = None, frame: str = "base_link",
           timings: dict[str, float] | None = None) -> PerceptionFrame:
    h, w = np.asarray(bundle.depth_m).shape[:2] if np.ndim(bundle.depth_m) >= 2 else (0, 0)
    return PerceptionFrame(bundle.stamp_ns, KnowledgeBase.create([]), plane, (),
                           tuple(rejections), np.zeros((h, w), dtype=np.uint16),
                           frame=frame, reason=reason,
                           timings=MappingProxyType(dict(timings or {})))


def check_bundle(bundle: SensorBundle) -> None:
    cam = bundle.camera
    depth = np.asarray(bundle.depth_m)
    rgb = np.asarray(bundle.rgb)
    if cam is None:
        raise PerceptionError("no calibration: the Kinect intrinsics are needed to "
                              "back-project the depth image")
    if depth.ndim != 2 or depth.shape != cam.shape:
        raise PerceptionError(
            f"depth image shape {depth.shape} does not match the calibration "
            f"({cam.height}, {cam.width})")
    if rgb.ndim != 3 or rgb.shape[:2] != depth.shape or rgb.shape[2] != 3:
        raise PerceptionError(
            f"colour image shape {rgb.shape} does not match the depth image {depth.shape} "
            "(expected (H, W, 3) registered to the depth)")
    if not np.issubdtype(depth.dtype, np.floating):
        raise PerceptionError(f"depth must be float metres, got dtype {depth.dtype}")
    if bundle.hires is not None:
        hc = bundle.hires_camera
        if hc is None or bundle.hires_to_base is None:
            raise PerceptionError("a 1394 image needs its calibration and pose")
        if np.asarray(bundle.hires).shape[:2] != hc.shape:
            raise PerceptionError(f"1394 image shape {np.asarray(bundle.hires).shape} does "
                                  f"not match its calibration ({hc.height}, {hc.width})")


def prepare(bundle: SensorBundle, config: PerceptionConfig, rejections: list[Rejection],
             timings: dict[str, float], points: np.ndarray | None = None) -> Context | str:
    t0 = time.perf_counter()
    organised = points is None
    if organised:
        check_bundle(bundle)
        depth = np.asarray(bundle.depth_m, dtype=np.float32)
        valid = valid_depth(depth, config.min_depth_m, config.max_depth_m)
        finite = np.isfinite(depth) & (depth > 0)
        what = "the depth image has no valid reading (all 0 or NaN)"
    else:
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        finite = np.all(np.isfinite(pts), axis=1) & np.any(pts != 0, axis=1)
        depth = np.linalg.norm(np.where(finite[:, None], pts, 0), axis=1)[None, :]
        finite = finite[None, :]
        valid = finite & (depth >= config.min_depth_m) & (depth <= config.max_depth_m)
        what = "the point cloud has no valid point (all NaN or zero)"
    if not finite.any():
        return what
    if not valid.any():
        med = float(np.median(depth[finite]))
        return (f"no reading within {config.min_depth_m:g}-{config.max_depth_m:g} m of the "
                f"sensor (median {med:.4g}: are the units or the depth scale right?)")
    depth = np.where(valid, depth, np.float32(np.nan))
    pose = bundle.camera_to_base
    if organised:
        cloud = back_project(depth, bundle.camera, pose).reshape(-1, 3)
        shape: tuple[int, int] | None = bundle.camera.shape
    else:
        cloud = np.where(valid.reshape(-1, 1), pts, np.float32(np.nan))
        if pose is not None:
            cloud = transform_points(cloud, pose)
        shape = None
    t0 = tick(timings, "back_projection", t0)
    if pose is not None:
        res = find_table(cloud, config, up=(0.0, 0.0, 1.0),
                         max_tilt_deg=config.plane_max_tilt_deg,
                         height_range=config.table_height_range_m, image_shape=shape)
    else:
        res = find_table(cloud, config, up=(0.0, -1.0, 0.0),
                         max_tilt_deg=config.unposed_tilt_deg, image_shape=shape)
    rejections.extend(res.rejections)
    if res.plane is None:
        tick(timings, "table", t0)
        return res.reason
    plane = res.plane
    if pose is None:  # the frame of the table: z up along its normal
        pose = table_frame(plane)
        cloud = transform_points(cloud, pose)
        inl = cloud[res.inliers]
        lo, hi = column_range(inl)
        plane = TablePlane((0.0, 0.0, 1.0), 0.0, vec3(lo), vec3(hi), plane.inliers, 0.0,
                           hull_xy(inl))
    tick(timings, "table", t0)
    return Context(bundle, config, None, cloud, depth, np.asarray(pose, dtype=np.float64),
                    plane, rejections, timings, organised=organised)


def tick(timings: dict[str, float], stage: str, t0: float) -> float:
    t = time.perf_counter()
    timings[stage] = timings.get(stage, 0.0) + (t - t0)
    return t


def segments(ctx: Context) -> list[Segment]:
    cfg = ctx.config
    t0 = time.perf_counter()
    mask, _ = above_table(ctx.points, ctx.plane, cfg)
    idx = np.flatnonzero(mask)
    labels, k = euclidean_clusters(ctx.points[idx], cfg.voxel_m, cfg.cluster_distance_m)
    t0 = ctx.tick("clustering", t0)
    order = np.argsort(labels, kind="stable")
    counts = np.bincount(labels, minlength=k)
    starts = np.concatenate([[0], np.cumsum(counts)])
    small = 0
    out: list[Segment] = []
    clusters = []
    for c in range(k):
        members = idx[order[starts[c]:starts[c + 1]]]
        if len(members) < cfg.min_cluster_points:
            small += 1
            continue
        clusters.append(members)
    merged = _merge_nested(ctx.points, clusters)
    comp = _depth_components(ctx, merged) if ctx.organised else None
    for members in merged:
        parts, np_ = relabel(comp[members]) if comp is not None else (members, 1)
        pieces = [members]
        if np_ > 1:
            sizes = np.bincount(parts)
            # a part is an object only when it is substantial: small islands behind a
            # depth edge are self-occlusions of one object (a can's rim, a handle)
            big = np.flatnonzero(sizes >= max(cfg.min_part_points,
                                              _DEPTH_PART_FRACTION * len(members)))
            if len(big) > 1:
                cand = [members[parts == b] for b in big]
                # the inside of a bowl or cup is behind its rim but within its footprint:
                # parts whose footprints mostly overlap are one object
                if not _footprints_overlap(ctx.points, cand):
                    pieces = cand
        for piece in pieces:
            seg = Segment(piece, support_height(ctx, piece), "depth" if len(pieces) > 1 else "")
            out.extend(layer_split(ctx, seg))
    if small:
        ctx.rejections.append(Rejection(
            "clustering", f"{small} cluster{'s' if small != 1 else ''}",
            f"fewer than {cfg.min_cluster_points} points (noise)"))
    kept: list[Segment] = []
    for seg in out:
        p = ctx.points[seg.idx]
        plo, phi = column_range(p)
        ext = phi - plo
        ext[2] = p[:, 2].max() - seg.support_z
        if len(seg.idx) < cfg.min_cluster_points:
            ctx.rejections.append(Rejection("clustering", "part", f"{len(seg.idx)} points, "
                                            f"fewer than {cfg.min_cluster_points}"))
        elif np.all(ext[:2] < cfg.min_object_size_m):
            ctx.rejections.append(Rejection(
                "clustering", f"cluster at ({p[:, 0].mean():.2f}, {p[:, 1].mean():.2f})",
                f"footprint {np.round(ext[:2], 3).tolist()} m, below "
                f"{cfg.min_object_size_m:g} m both ways (a sliver of edge noise)"))
        else:
            kept.append(seg)
    ctx.tick("splitting", t0)
    return kept


def _depth_components(ctx: Context, clusters: list[np.ndarray]) -> np.ndarray:
    """Per pixel of the image, its depth-edge part (``depth_edge_parts``) within its
    cluster, all clusters at once (one neighbour search and one labelling instead of one
    per cluster); -1 outside the clusters."""
    n = len(ctx.points)
    group = np.full(n, -1, dtype=np.int64)
    for g, members in enumerate(clusters):
        group[members] = g
    pix = np.flatnonzero(group >= 0)
    comp = np.full(n, -1, dtype=np.int64)
    comp[pix] = depth_edge_components(pix, group[pix], ctx.depth, ctx.config.depth_jump_m)
    return comp


def _merge_nested(points: np.ndarray, clusters: list[np.ndarray]) -> list[np.ndarray]:
    """Clusters that occupy one footprint at the same heights are one object: the inside
    of a bowl or a cup, cut from its outside where the sensor misses the thin rim. (Two
    objects cannot share a footprint at the same height; a stack's parts are at different
    heights and stay apart.)"""
    n = len(clusters)
    if n < 2:
        return clusters
    lo = np.array([np.percentile(points[c], 5, axis=0) for c in clusters])
    hi = np.array([np.percentile(points[c], 95, axis=0) for c in clusters])
    iu, ju = np.triu_indices(n, 1)
    inter = np.clip(np.minimum(hi[iu], hi[ju]) - np.maximum(lo[iu], lo[ju]), 0, None)
    ext = hi - lo
    area = ext[:, 0] * ext[:, 1]
    flat = inter[:, 0] * inter[:, 1] > 0.5 * np.minimum(area[iu], area[ju])
    level = inter[:, 2] > 0.5 * np.minimum(ext[iu, 2], ext[ju, 2])
    both = flat & level
    if not both.any():
        return clusters
    lab = connected_components(n, iu[both], ju[both])
    return [np.concatenate([clusters[i] for i in np.flatnonzero(lab == r)])
            for r in np.unique(lab)]


def _footprints_overlap(points: np.ndarray, parts: list[np.ndarray],
                        fraction: float = 0.5) -> bool:
    """Whether two of the parts' x-y bounding boxes overlap by more than ``fraction`` of
    the smaller one's area."""
    boxes = []
    for idx in parts:
        p = points[idx, :2]
        boxes.append((np.percentile(p, 5, axis=0), np.percentile(p, 95, axis=0)))
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            (alo, ahi), (blo, bhi) = boxes[i], boxes[j]
            inter = np.prod(np.clip(np.minimum(ahi, bhi) - np.maximum(alo, blo), 0, None))
            small = min(np.prod(ahi - alo), np.prod(bhi - blo))
            if small > 0 and inter > fraction * small:
                return True
    return False


def support_height(ctx: Context, idx: np.ndarray) -> float:
    """The table's height under the points (what they stand on)."""
    c = np.nanmean(ctx.points[idx], axis=0)
    nx, ny, nz = ctx.plane.normal
    return float(-(ctx.plane.offset + nx * c[0] + ny * c[1]) / nz)


def layer_split(ctx: Context, seg: Segment) -> list[Segment]:
    p = ctx.points[seg.idx]
    cuts = layer_heights(p, ctx.config, seg.support_z, MIN_PART_HEIGHT_M)
    if not cuts:
        return [seg]
    z = float(cuts[0])
    low, up = seg.idx[p[:, 2] < z], seg.idx[p[:, 2] >= z]
    if min(len(low), len(up)) < ctx.config.min_part_points:
        return [seg]
    return [Segment(up, z, "layers"), Segment(low, seg.support_z, "layers")]


def measured_size(ctx: Context, seg: Segment) -> tuple[float, float, float]:
    p = ctx.points[seg.idx]
    lo, hi = np.percentile(p, 1, axis=0), np.percentile(p, 99, axis=0)
    return (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2] - seg.support_z))


def object_box(ctx: Context, seg: Segment) -> tuple[np.ndarray, np.ndarray]:
    """Centre and extents of a segment's box (its points' 0.5 and 99.5 percentiles, so a
    few flying pixels at depth edges do not stretch it), its bottom on what it stands
    on. Computed once per segment."""
    if seg.box is None:
        p = ctx.points[seg.idx]
        lo, hi = np.percentile(p, (0.5, 99.5), axis=0)
        lo[2] = min(lo[2], seg.support_z)
        seg.box = ((lo + hi) / 2, hi - lo)
    return seg.box


def splat_radius(b: SensorBundle) -> int:
    """Pixels each Kinect point covers around its projection in the 1394 image: the
    points are about ``f_1394 / f_kinect`` pixels apart there (at similar distances)."""
    ratio = float(b.hires_camera.fx) / float(b.camera.fx) if b.hires_camera else 1.0
    return max(1, int(np.ceil((ratio - 1) / 2)))


def fill_dropouts(mask: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """An object's pixel mask with the holes of its depth filled: the pixels inside the
    convex hull of its pixels that have no depth reading (dark, shiny or grazing surfaces
    return none) join it; pixels with a reading keep the object they belong to."""
    out, _ = fill_dropouts_idx(np.flatnonzero(mask), depth)
    return out.reshape(mask.shape)


def fill_dropouts_idx(pixels: np.ndarray, depth: np.ndarray,
                      ) -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """:func:`fill_dropouts` of the mask of ``pixels`` (flat indices into the ``(H, W)``
    ``depth``): ``(mask (H, W) bool, (y0, y1, x0, x1))``, the box that holds it (only that
    box of the image is touched)."""
    h, w = depth.shape
    out = np.zeros((h, w), dtype=bool)
    pix = np.asarray(pixels, dtype=np.int64)
    if len(pix) == 0:
        return out, (0, 0, 0, 0)
    ys, xs = np.divmod(pix, w)
    y0, y1, x0, x1 = int(ys.min()), int(ys.max()) + 1, int(xs.min()), int(xs.max()) + 1
    ys -= y0
    xs -= x0
    sub = out[y0:y1, x0:x1]
    sub[ys, xs] = True
    hull = cv2.convexHull(np.stack([xs, ys], axis=1).astype(np.int32).reshape(-1, 1, 2))
    filled = np.zeros(sub.shape, np.uint8)
    cv2.fillConvexPoly(filled, hull, 1)
    sub |= filled.astype(bool) & ~np.isfinite(depth[y0:y1, x0:x1])
    return out, (y0, y1, x0, x1)


def vec3(a: np.ndarray) -> tuple[float, float, float]:
    return (round(float(a[0]), 6), round(float(a[1]), 6), round(float(a[2]), 6))
