"""The geometric stages of one frame, on a shared context (used by the perceiver).

:func:`prepare` validates the bundle, back-projects the valid depth readings and finds
the table (deriving the frame from it when the camera pose is unknown); :func:`segments`
clusters the points above the table and splits clusters at depth discontinuities and at
the height-profile steps of stacks; :func:`object_box` gives an object's box, reaching
down to what it stands on. See :mod:`pipeline.perception.perceiver` for the whole.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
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
    STAT_POINTS,
    back_project_grid,
    back_project_pixels,
    column_mean,
    column_range,
    pixel_rays,
    plane_in_camera,
    put_rows,
    sample_points,
    sorted_columns,
    sorted_percentiles,
    take_rows,
    transform_points,
    view_heading,
)
from pipeline.perception.occlusion import OcclusionConfig, occluded_pieces
from pipeline.perception.profile import PROFILE_POINTS, stack_heights
from pipeline.perception.segment import depth_edge_components, euclidean_clusters
from pipeline.perception.split import (
    PartGuess,
    join_top_faces,
    merge_nested,
    overlapping_footprints,
    resting_heights,
    side_by_side,
)
from pipeline.perception.table import (
    above_table,
    find_table,
    hull_xy,
    inside_hull,
    table_frame,
)

__all__ = [
    "MIN_PART_HEIGHT_M",
    "STAT_POINTS",
    "TABLE_STRIDE",
    "Context",
    "Segment",
    "check_bundle",
    "empty_frame",
    "measured_size",
    "object_box",
    "prepare",
    "sample_percentiles",
    "sample_points",
    "segment_points",
    "segment_sample",
    "segments",
    "sorted_sample",
    "support_height",
    "tick",
    "vec3",
]

TABLE_STRIDE = 2
"""The table is found on every this-many-th row and column of an organised image (a
quarter of the pixels: plenty for a plane and its extent)."""

MIN_PART_HEIGHT_M = 0.02
"""A part of a split stack (or of a low object beside a tall one) is at least this tall:
flat things of a table top (a chocolate bar's box, a phone, a book lying down) are 2-3 cm
high, a bottle's cap or a mug's handle is not a part (they show no footprint step of their
own: see ``layer_heights``)."""


_DEPTH_PART_FRACTION = 0.15
"""A part separated by depth discontinuities holds at least this fraction of its
cluster's points."""

_Supports = dict[int, tuple[np.ndarray, float]]  # id(sample) -> (sample, support height)


@dataclass(slots=True)
class Segment:
    """One object candidate: indices into the frame's points, what it stands on."""

    idx: np.ndarray
    support_z: float
    split_by: str = ""
    guess: PartGuess | None = None
    box: tuple[np.ndarray, np.ndarray] | None = None
    parent: tuple[np.ndarray, np.ndarray] | None = None
    sample: np.ndarray | None = None
    """Its points' :func:`sample_points` once computed (:func:`segment_sample`)."""
    points: np.ndarray | None = None
    """Its points once gathered (:func:`segment_points`)."""


def segment_sample(ctx: Context, seg: Segment) -> np.ndarray:
    """``sample_points(ctx.points, seg.idx)``, gathered once per segment."""
    if seg.sample is None:
        seg.sample = sample_points(ctx.points, seg.idx)
    return seg.sample


def sorted_sample(ctx: Context, sample: np.ndarray) -> np.ndarray:
    """The sample's :func:`~pipeline.perception.geometry.sorted_columns`, sorted once per
    frame (a cluster's footprint, box, size and height profile read the same sample)."""
    hit = ctx.sorted_samples.get(id(sample))
    if hit is None or hit[0] is not sample:
        hit = (sample, sorted_columns(sample))
        ctx.sorted_samples[id(sample)] = hit
    return hit[1]


def sample_percentiles(ctx: Context, sample: np.ndarray, q: tuple[float, ...],
                       ) -> np.ndarray:
    """``column_percentiles(sample, q)`` from the :func:`sorted_sample`."""
    return sorted_percentiles(sorted_sample(ctx, sample), q)


def segment_points(ctx: Context, seg: Segment) -> np.ndarray:
    """``ctx.points[seg.idx]``, gathered once per segment (its sample too, when it is all
    of them)."""
    if seg.points is None:
        seg.points = take_rows(ctx.points, seg.idx)
        if seg.sample is None and len(seg.idx) <= STAT_POINTS:
            seg.sample = seg.points
    return seg.points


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
    candidates: np.ndarray | None = None
    """The indices of the points above the table (``None``: not computed yet)."""
    candidate_points: np.ndarray | None = None
    """``points[candidates]`` when it is at hand (``None``: gather it)."""
    sorted_samples: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    """The :func:`~pipeline.perception.geometry.sorted_columns` of the samples of
    :func:`sample_percentiles`, by the sample's ``id`` (with the sample, which keeps it
    alive)."""

    def tick(self, stage: str, t0: float) -> float:
        t = time.process_time()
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
    if points is None:
        return _prepare_organised(bundle, config, rejections, timings)
    t0 = time.process_time()
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    finite = np.all(np.isfinite(pts), axis=1) & np.any(pts != 0, axis=1)
    depth = np.linalg.norm(np.where(finite[:, None], pts, 0), axis=1)[None, :]
    finite = finite[None, :]
    valid = finite & (depth >= config.min_depth_m) & (depth <= config.max_depth_m)
    if not finite.any():
        return "the point cloud has no valid point (all NaN or zero)"
    if not valid.any():
        return _out_of_range(config, depth[finite])
    depth = np.where(valid, depth, np.float32(np.nan))
    pose = bundle.camera_to_base
    cloud = np.where(valid.reshape(-1, 1), pts, np.float32(np.nan))
    if pose is not None:
        cloud = transform_points(cloud, pose)
    t0 = tick(timings, "back_projection", t0)
    res = _find_table(cloud, config, pose is not None, None, 2)
    rejections.extend(res.rejections)
    if res.plane is None:
        tick(timings, "table", t0)
        return res.reason
    plane = res.plane
    if pose is None:  # the frame of the table: z up along its normal
        pose = table_frame(plane)
        cloud = transform_points(cloud, pose)
        plane = _plane_in_table_frame(plane, cloud[res.inliers])
    tick(timings, "table", t0)
    return Context(bundle, config, None, cloud, depth, np.asarray(pose, dtype=np.float64),
                    plane, rejections, timings, organised=False)


def _out_of_range(config: PerceptionConfig, readings: np.ndarray) -> str:
    med = float(np.median(readings))
    return (f"no reading within {config.min_depth_m:g}-{config.max_depth_m:g} m of the "
            f"sensor (median {med:.4g}: are the units or the depth scale right?)")


def _find_table(cloud: np.ndarray, config: PerceptionConfig, posed: bool,
                shape: tuple[int, int] | None, stride: int) -> Any:
    if posed:
        return find_table(cloud, config, up=(0.0, 0.0, 1.0),
                          max_tilt_deg=config.plane_max_tilt_deg,
                          height_range=config.table_height_range_m, image_shape=shape,
                          refine_stride=stride)
    return find_table(cloud, config, up=(0.0, -1.0, 0.0),
                      max_tilt_deg=config.unposed_tilt_deg, image_shape=shape,
                      refine_stride=stride)


def _plane_in_table_frame(plane: TablePlane, inliers: np.ndarray) -> TablePlane:
    lo, hi = column_range(inliers)
    return TablePlane((0.0, 0.0, 1.0), 0.0, vec3(lo), vec3(hi), plane.inliers, 0.0,
                      hull_xy(inliers))


def _prepare_organised(bundle: SensorBundle, config: PerceptionConfig,
                       rejections: list[Rejection], timings: dict[str, float],
                       ) -> Context | str:
    """An organised frame, without back-projecting every pixel: the table is found on
    every second row and column (:data:`TABLE_STRIDE`), each pixel's height above it
    comes from its depth and its ray (``z (n_cam . ray) + d_cam``), and only the pixels
    above the table become points."""
    t0 = time.process_time()
    check_bundle(bundle)
    cam = bundle.camera
    raw = np.asarray(bundle.depth_m, dtype=np.float32)
    valid = _in_range(raw, config.min_depth_m, config.max_depth_m)
    if not valid.any():
        finite = np.isfinite(raw) & (raw > 0)
        if not finite.any():
            return "the depth image has no valid reading (all 0 or NaN)"
        return _out_of_range(config, raw[finite])
    # np.where(valid, raw, NaN) as one masked copy (OpenCV: several times faster)
    depth = np.full(raw.shape, np.nan, dtype=np.float32)
    cv2.copyTo(raw, valid.view(np.uint8), depth)
    pose = bundle.camera_to_base
    s = TABLE_STRIDE
    gdepth = depth[::s, ::s]
    gshape = (gdepth.shape[0], gdepth.shape[1])
    grid = back_project_grid(gdepth, cam, s, pose)
    t0 = tick(timings, "back_projection", t0)
    res = _find_table(grid, config, pose is not None, gshape, 1)
    rejections.extend(res.rejections)
    if res.plane is None:
        tick(timings, "table", t0)
        return res.reason
    plane = res.plane
    if pose is None:  # the frame of the table: z up along its normal
        pose = table_frame(plane)
        plane = _plane_in_table_frame(plane, transform_points(grid[res.inliers], pose))
    pose = np.asarray(pose, dtype=np.float64)
    t0 = tick(timings, "table", t0)
    # every pixel's height above the table, from its depth along its ray
    n_cam, d_cam = plane_in_camera(plane.normal, plane.offset, pose)
    rx, ry = pixel_rays(cam)
    slope = np.add(np.float32(n_cam[0]) * rx[None, :], np.float32(n_cam[1]) * ry[:, None])
    slope += np.float32(n_cam[2])  # in place: (a + b) + c as before, one image fewer
    height = np.multiply(slope, depth, out=slope)  # in place: one image fewer
    height += np.float32(d_cam)
    cand = _in_range(height, config.min_height_m, config.max_height_m)
    # the table's inliers at full resolution, as the grid's count them
    plane = replace(plane, inliers=int(np.count_nonzero(res.inliers)) * s * s)
    idx = np.flatnonzero(cand)
    pts = back_project_pixels(depth, idx, cam, pose)
    inside = inside_hull(pts, plane.hull, config.table_margin_m)
    if not inside.all():
        idx, pts = idx[inside], take_rows(pts, inside)
    cloud = np.full((cam.height * cam.width, 3), np.nan, dtype=np.float32)
    put_rows(cloud, idx, pts)
    tick(timings, "points_above", t0)
    return Context(bundle, config, None, cloud, depth, pose, plane, rejections, timings,
                   organised=True, candidates=idx, candidate_points=pts)


def _in_range(image: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``(lo <= image) & (image <= hi)`` of a float32 image (NaN is out), in one pass
    (OpenCV's ``inRange``, the bounds in float32 as numpy compares them)."""
    if image.ndim != 2 or image.size == 0:
        with np.errstate(invalid="ignore"):
            return (image >= lo) & (image <= hi)
    m = np.asarray(cv2.inRange(image, lo, hi), dtype=np.uint8)
    np.bitwise_and(m, 1, out=m)  # 255 -> 1: a valid bool view
    return m.view(bool)


def tick(timings: dict[str, float], stage: str, t0: float) -> float:
    t = time.process_time()
    timings[stage] = timings.get(stage, 0.0) + (t - t0)
    return t


def segments(ctx: Context) -> list[Segment]:
    """The object candidates of a frame: the points above the table clustered, the
    clusters split at depth discontinuities and at the steps of their height profiles;
    what is too small is rejected."""
    cfg = ctx.config
    t0 = time.process_time()
    if ctx.candidates is None:
        mask, _ = above_table(ctx.points, ctx.plane, cfg)
        ctx.candidates = np.flatnonzero(mask)
    idx = ctx.candidates
    cand_pts = ctx.points[idx] if ctx.candidate_points is None else ctx.candidate_points
    labels, k = euclidean_clusters(cand_pts, cfg.voxel_m, cfg.cluster_distance_m)
    t0 = ctx.tick("clustering", t0)
    # a stable sort of small integers is a radix sort
    order = np.argsort(labels.astype(np.uint16) if k <= 1 << 16 else labels, kind="stable")
    counts = np.bincount(labels, minlength=k)
    starts = np.concatenate([[0], np.cumsum(counts)])
    joined: np.ndarray | None = None
    known: list[np.ndarray | None]
    # the support heights already computed, by their sample (the same array object: it is
    # held with its height, so that no other array can take its id)
    support_of: _Supports = {}
    if ctx.organised:
        clusters, known, small, joined = _join_occluded(ctx, idx, order, starts, counts,
                                                        support_of)
    else:
        small = int(np.count_nonzero(counts < cfg.min_cluster_points))
        clusters = [idx[order[starts[c]:starts[c + 1]]] for c in range(k)
                    if counts[c] >= cfg.min_cluster_points]
        known = [None] * len(clusters)
    view = view_heading(ctx.pose)   # the heading away from the sensor
    merged, samples = merge_nested(ctx.points, clusters, [
        sample_points(ctx.points, c) if sm is None else sm
        for c, sm in zip(clusters, known, strict=True)],
        lambda sm, q: sample_percentiles(ctx, sm, q), view)
    comp = _depth_components(ctx, merged) if ctx.organised else None
    pieces: list[tuple[np.ndarray, str, np.ndarray | None, float | None]] = []
    for g, members in enumerate(merged):
        split = [members]
        # the pieces of an occluded surface are apart in the image: no depth split
        if comp is not None and not (joined is not None and joined[members].any()):
            c = comp[g]
            lo = int(c.min())
            sizes = np.bincount(c - lo)
            # a part is an object only when it is substantial: small islands behind
            # a depth edge are self-occlusions of one object (a can's rim, a handle)
            big = np.flatnonzero(sizes >= max(cfg.min_part_points,
                                              _DEPTH_PART_FRACTION * len(members)))
            if len(big) > 1:
                # the big parts in order of their first pixel (as relabel numbers them)
                firsts = [int(np.argmax(c == lo + b)) for b in big]
                big = big[np.argsort(firsts, kind="stable")]
                cand = [members[c == lo + b] for b in big]
                # the inside of a bowl or cup is behind its rim: one object
                if not overlapping_footprints(ctx.points, cand, view=view):
                    split = join_top_faces(ctx.points, _rejoin_occluded(ctx, cand),
                                           support_height(ctx, members), MIN_PART_HEIGHT_M)
        if len(split) == 1:
            pieces.append((members, "", samples[g], None))
        else:   # on the table, or resting on a nearer part
            smps = [sample_points(ctx.points, p) for p in split]
            rests, mid = resting_heights(ctx.points, members, split, smps, [support_height(
                ctx, p, sm) for p, sm in zip(split, smps, strict=True)], MIN_PART_HEIGHT_M,
                cfg.min_part_points, view=view)
            pieces.extend(zip(split, ["depth"] * len(split), smps, rests, strict=True))
            pieces.extend((p, "depth", None, r) for p, r in mid)
    out: list[Segment] = []
    for piece, how, smp, rest in pieces:
        if len(piece):
            sample = sample_points(ctx.points, piece) if smp is None else smp
            hit = support_of.get(id(sample))
            sup = rest if rest is not None else hit[1] if hit is not None and hit[0] is sample \
                else support_height(ctx, piece, sample)
            out.extend(layer_split(ctx, Segment(piece, sup, how, sample=sample)))
    if small:
        ctx.rejections.append(Rejection(
            "clustering", f"{small} cluster{'s' if small != 1 else ''}",
            f"fewer than {cfg.min_cluster_points} points (noise)"))
    kept: list[Segment] = []
    for seg in out:
        if len(seg.idx) < cfg.min_cluster_points:
            ctx.rejections.append(Rejection("clustering", "part", f"{len(seg.idx)} points, "
                                            f"fewer than {cfg.min_cluster_points}"))
            continue
        if _wide_sample(ctx, seg):  # its points are at least as wide: no need to look
            kept.append(seg)
            continue
        p = segment_points(ctx, seg)
        plo, phi = column_range(p)
        ext = phi - plo
        if np.all(ext[:2] < cfg.min_object_size_m):
            ctx.rejections.append(Rejection(
                "clustering", f"cluster at ({p[:, 0].mean():.2f}, {p[:, 1].mean():.2f})",
                f"footprint {np.round(ext[:2], 3).tolist()} m, below "
                f"{cfg.min_object_size_m:g} m both ways (a sliver of edge noise)"))
        else:
            kept.append(seg)
    ctx.tick("splitting", t0)
    return kept


def _wide_sample(ctx: Context, seg: Segment) -> bool:
    """Whether a segment's sample alone spans ``min_object_size_m`` in x or y (then all
    of its points do: their float32 extent is at least the sample's, rounding being
    monotonic)."""
    if seg.sample is None and len(seg.idx) <= STAT_POINTS:
        segment_points(ctx, seg)  # its points are its sample: gathered once
    cols = sorted_sample(ctx, segment_sample(ctx, seg))
    ext = cols[:2, -1].astype(np.float32) - cols[:2, 0].astype(np.float32)
    return bool(np.any(ext >= ctx.config.min_object_size_m))



def _join_pieces(ctx: Context, parts: list[np.ndarray], config: OcclusionConfig | None = None,
                 samples: list[np.ndarray] | None = None,
                 support_of: _Supports | None = None) -> list[list[int]]:
    """The groups (indices into ``parts``, each group ascending, groups in order of their
    first part) of the pieces of one occluded surface among ``parts``
    (:func:`pipeline.perception.occlusion.occluded_pieces`); ``samples`` are the parts'
    :func:`sample_points` when at hand (then ``support_of`` gets each one's support
    height, by the sample's ``id``)."""
    if samples is None:
        sup = np.array([support_height(ctx, p) for p in parts])
    else:
        sup = np.array([support_height(ctx, p, sm) for p, sm in zip(parts, samples,
                                                                    strict=True)])
        if support_of is not None:
            support_of.update((id(sm), (sm, float(h)))
                              for sm, h in zip(samples, sup, strict=True))
    group = occluded_pieces(parts, ctx.points, ctx.depth, float(ctx.bundle.camera.fx),
                            ctx.config.depth_jump_m, sup, config)
    return [np.flatnonzero(group == r).tolist() for r in np.unique(group).tolist()]


def _union(parts: list[np.ndarray], members: list[int]) -> np.ndarray:
    """The pixels of ``parts[members]``, in raster order (one part: as it is)."""
    if len(members) == 1:
        return parts[members[0]]
    return np.sort(np.concatenate([parts[m] for m in members]))


def _join_occluded(ctx: Context, idx: np.ndarray, order: np.ndarray, starts: np.ndarray,
                   counts: np.ndarray, support_of: _Supports | None = None,
                   ) -> tuple[list[np.ndarray], list[np.ndarray | None], int, np.ndarray | None]:
    """The clusters (pixels, by cluster label) with the pieces of one occluded surface
    joined (:func:`_join_pieces`), those with at least ``min_cluster_points`` points; their
    :func:`sample_points` (``None`` for a joined one: not computed yet); the number of the
    others (noise), and a mask of the pixels (flat) of joined clusters (None: none
    joined). ``support_of`` gets the samples' support heights (:func:`_join_pieces`)."""
    cfg = ctx.config
    occ = OcclusionConfig()
    keep = np.flatnonzero(counts >= occ.min_piece_points)
    parts = [idx[order[starts[c]:starts[c + 1]]] for c in keep.tolist()]
    samples = [sample_points(ctx.points, p) for p in parts]  # gathered once
    out: list[np.ndarray] = []
    out_samples: list[np.ndarray | None] = []
    joined = None
    # noise: the clusters too small to be a piece, and the groups left too small
    small = int(np.count_nonzero(counts < occ.min_piece_points))
    for members in _join_pieces(ctx, parts, occ, samples, support_of):
        c = _union(parts, members)
        if len(c) < cfg.min_cluster_points:
            small += len(members)
            continue
        if len(members) > 1:
            if joined is None:
                joined = np.zeros(len(ctx.points), dtype=bool)
            joined[c] = True
        out.append(c)
        out_samples.append(samples[members[0]] if len(members) == 1 else None)
    return out, out_samples, small, joined


def _rejoin_occluded(ctx: Context, parts: list[np.ndarray]) -> list[np.ndarray]:
    """Depth-edge parts of one cluster, those that are pieces of one occluded surface
    (:func:`_join_pieces`: the object in front that cut them apart is what the depth
    edges are) joined again."""
    return [_union(parts, members) for members in _join_pieces(ctx, parts)]


def _depth_components(ctx: Context, clusters: list[np.ndarray]) -> list[np.ndarray]:
    """Per cluster, the depth-edge part (``depth_edge_parts``) of each of its pixels, all
    clusters at once (one labelling instead of one per cluster)."""
    if not clusters:
        return []
    pix = np.concatenate(clusters)
    group = np.repeat(np.arange(len(clusters)), [len(c) for c in clusters])
    lab = depth_edge_components(pix, group, ctx.depth, ctx.config.depth_jump_m)
    return np.split(lab, np.cumsum([len(c) for c in clusters])[:-1])


def support_height(ctx: Context, idx: np.ndarray, sample: np.ndarray | None = None,
                   ) -> float:
    """The table's height under the points (what they stand on); ``sample`` is their
    :func:`sample_points` when at hand."""
    c = column_mean(sample_points(ctx.points, idx) if sample is None else sample)
    nx, ny, nz = ctx.plane.normal
    return float(-(ctx.plane.offset + nx * c[0] + ny * c[1]) / nz)


def layer_split(ctx: Context, seg: Segment) -> list[Segment]:
    profile = (segment_sample(ctx, seg) if PROFILE_POINTS == STAT_POINTS
               else sample_points(ctx.points, seg.idx, PROFILE_POINTS))
    # by_area: no step of the larger extent, one of the area (taken for a stack only)
    cuts, by_area = stack_heights(profile, ctx.config, seg.support_z, MIN_PART_HEIGHT_M,
                                  sorted_sample(ctx, profile)[2]
                                  if len(profile) <= PROFILE_POINTS else None)
    if not cuts:
        return [seg]
    z = float(cuts[0])
    pz = ctx.points[seg.idx, 2]
    low, up = seg.idx[pz < z], seg.idx[pz >= z]
    if min(len(low), len(up)) < ctx.config.min_part_points:
        return [seg]
    low_pts = take_rows(ctx.points, low)
    side = side_by_side(take_rows(ctx.points, up), low_pts, ctx.config.min_part_points,
                        ctx.config.min_object_size_m)
    if side is not None and by_area:
        return [seg]
    if side is not None:  # a low object beside a tall one: both stand on the table
        tall = side.tall(low_pts)
        a, b = np.sort(np.concatenate([up, low[tall]])), low[~tall]
        if min(len(a), len(b)) >= ctx.config.min_part_points:
            sb = sample_points(ctx.points, b)
            return [Segment(a, seg.support_z, "side by side"),
                    Segment(b, support_height(ctx, b, sb), "side by side", sample=sb)]
    return [Segment(up, z, "layers"), Segment(low, seg.support_z, "layers")]


def measured_size(ctx: Context, seg: Segment) -> tuple[float, float, float]:
    lo, hi = sample_percentiles(ctx, segment_sample(ctx, seg), (1, 99))
    return (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2] - seg.support_z))


def object_box(ctx: Context, seg: Segment) -> tuple[np.ndarray, np.ndarray]:
    """Centre and extents of a segment's box (its points' 0.5 and 99.5 percentiles, so a
    few flying pixels at depth edges do not stretch it), its bottom on what it stands
    on. Computed once per segment."""
    if seg.box is None:
        lo, hi = sample_percentiles(ctx, segment_sample(ctx, seg), (0.5, 99.5))
        lo[2] = min(lo[2], seg.support_z)
        seg.box = ((lo + hi) / 2, hi - lo)
    return seg.box


def vec3(a: np.ndarray) -> tuple[float, float, float]:
    return (round(float(a[0]), 6), round(float(a[1]), 6), round(float(a[2]), 6))
