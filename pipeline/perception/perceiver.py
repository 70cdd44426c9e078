"""Perception of one frame, and of a sequence of frames with tracking.

:func:`perceive` runs the stages on one :class:`~pipeline.perception.frame.SensorBundle`:

1. the valid depth readings (``min_depth_m``..``max_depth_m``) are back-projected into
   ``base_link`` (or, without a camera pose, into the camera frame);
2. the table (:func:`pipeline.perception.table.find_table`); without a pose the frame is
   then derived from it (z up along its normal, x away from the sensor) and
   ``PerceptionFrame.frame`` says ``table``;
3. the points above the table are clustered (voxel-grid Euclidean clustering); clusters
   with fewer than ``min_cluster_points`` points or smaller than ``min_object_size_m``
   along every axis are dropped as noise (a rejection each);
4. clusters are split at depth discontinuities of the organised image and at the
   height-profile steps of stacks (:mod:`pipeline.perception.split`);
5. each object is recognised (``recognize`` of :mod:`pipeline.perception.recognition` on
   the 1394 view when the bundle has one, else the Kinect colour image), the paper's size
   filter drops recognitions whose size disagrees with the library's; a tall cluster that
   no library object explains whole is tried as a stack of two recognised objects;
6. boxes: each object's box reaches down to what it stands on (the table, or the object
   below it in a stack), since the Kinect does not see behind and under objects; ids in
   the paper's order (:func:`pipeline.perception.tracking.paper_order`);
7. the relations (gated Eq. 2) and their probabilities (a softmax over the gated scores).

:class:`Perceiver` keeps tracks between frames: an object that is where it was keeps its
id and recognition, and recognition runs only for new or changed objects.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from pipeline.kb import KBObject, KnowledgeBase
from pipeline.perception.frame import (
    PerceivedObject,
    PerceptionConfig,
    PerceptionError,
    PerceptionFrame,
    Rejection,
    SensorBundle,
    TablePlane,
)
from pipeline.perception.geometry import back_project, splat_mask, transform_points, valid_depth
from pipeline.perception.relations import Box, relation_probabilities, spatial_relations
from pipeline.perception.segment import depth_edge_parts, euclidean_clusters
from pipeline.perception.split import (
    PartGuess,
    layer_heights,
    recognition_split,
    size_consistent,
)
from pipeline.perception.table import above_table, find_table, hull_xy, table_frame
from pipeline.perception.tracking import Track, Tracker, paper_order

__all__ = ["UNKNOWN", "Perceiver", "perceive", "perceive_points"]

UNKNOWN = "unknown"
"""The name of an object recognition could not name (it keeps its geometry)."""

_MIN_PART_HEIGHT_M = 0.03
"""A part of a split stack is at least this tall (no object of a table top is flatter)."""


_MAX_SPLIT_CANDIDATES = 6
"""Cut heights a recognition split tries at most (the likeliest first)."""

_DEPTH_PART_FRACTION = 0.15
"""A part separated by depth discontinuities holds at least this fraction of its
cluster's points."""


@dataclass(slots=True)
class _Segment:
    """One object candidate: indices into the frame's points, what it stands on."""

    idx: np.ndarray
    support_z: float
    split_by: str = ""
    guess: PartGuess | None = None


@dataclass(slots=True)
class _Context:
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
    _hires: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None

    def tick(self, stage: str, t0: float) -> float:
        t = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + (t - t0)
        return t


def _empty(bundle: SensorBundle, reason: str, rejections: list[Rejection],
           plane: TablePlane | None = None, frame: str = "base_link",
           timings: dict[str, float] | None = None) -> PerceptionFrame:
    h, w = np.asarray(bundle.depth_m).shape[:2] if np.ndim(bundle.depth_m) >= 2 else (0, 0)
    return PerceptionFrame(bundle.stamp_ns, KnowledgeBase.create([]), plane, (),
                           tuple(rejections), np.zeros((h, w), dtype=np.uint16),
                           frame=frame, reason=reason,
                           timings=MappingProxyType(dict(timings or {})))


def _check(bundle: SensorBundle) -> None:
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


def _prepare(bundle: SensorBundle, config: PerceptionConfig, rejections: list[Rejection],
             timings: dict[str, float], points: np.ndarray | None = None) -> _Context | str:
    t0 = time.perf_counter()
    organised = points is None
    if organised:
        _check(bundle)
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
    t0 = _tick(timings, "back_projection", t0)
    if pose is not None:
        res = find_table(cloud, config, up=(0.0, 0.0, 1.0),
                         max_tilt_deg=config.plane_max_tilt_deg,
                         height_range=config.table_height_range_m, image_shape=shape)
    else:
        res = find_table(cloud, config, up=(0.0, -1.0, 0.0),
                         max_tilt_deg=config.unposed_tilt_deg, image_shape=shape)
    rejections.extend(res.rejections)
    if res.plane is None:
        _tick(timings, "table", t0)
        return res.reason
    plane = res.plane
    if pose is None:  # the frame of the table: z up along its normal
        pose = table_frame(plane)
        cloud = transform_points(cloud, pose)
        inl = cloud[res.inliers]
        lo, hi = inl.min(axis=0), inl.max(axis=0)
        plane = TablePlane((0.0, 0.0, 1.0), 0.0, _vec(lo), _vec(hi), plane.inliers, 0.0,
                           hull_xy(inl))
    _tick(timings, "table", t0)
    return _Context(bundle, config, None, cloud, depth, np.asarray(pose, dtype=np.float64),
                    plane, rejections, timings, organised=organised)


def _tick(timings: dict[str, float], stage: str, t0: float) -> float:
    t = time.perf_counter()
    timings[stage] = timings.get(stage, 0.0) + (t - t0)
    return t


def _segments(ctx: _Context) -> list[_Segment]:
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
    out: list[_Segment] = []
    for c in range(k):
        members = idx[order[starts[c]:starts[c + 1]]]
        if len(members) < cfg.min_cluster_points:
            small += 1
            continue
        parts, np_ = (depth_edge_parts(members, ctx.depth, cfg.depth_jump_m)
                      if ctx.organised else (members, 1))
        pieces = [members]
        if np_ > 1:
            sizes = np.bincount(parts)
            # a part is an object only when it is substantial: small islands behind a
            # depth edge are self-occlusions of one object (a can's rim, a handle)
            big = np.flatnonzero(sizes >= max(cfg.min_part_points,
                                              _DEPTH_PART_FRACTION * len(members)))
            if len(big) > 1:
                pieces = [members[parts == b] for b in big]
        for piece in pieces:
            seg = _Segment(piece, _support(ctx, piece), "depth" if len(pieces) > 1 else "")
            out.extend(_layer_split(ctx, seg))
    if small:
        ctx.rejections.append(Rejection(
            "clustering", f"{small} cluster{'s' if small != 1 else ''}",
            f"fewer than {cfg.min_cluster_points} points (noise)"))
    kept: list[_Segment] = []
    for seg in out:
        p = ctx.points[seg.idx]
        ext = p.max(axis=0) - p.min(axis=0)
        ext[2] = p[:, 2].max() - seg.support_z
        if len(seg.idx) < cfg.min_cluster_points:
            ctx.rejections.append(Rejection("clustering", "part", f"{len(seg.idx)} points, "
                                            f"fewer than {cfg.min_cluster_points}"))
        elif np.all(ext < cfg.min_object_size_m):
            ctx.rejections.append(Rejection(
                "clustering", f"cluster at ({p[:, 0].mean():.2f}, {p[:, 1].mean():.2f})",
                f"extent {np.round(ext, 3).tolist()} m below {cfg.min_object_size_m:g} m"))
        else:
            kept.append(seg)
    ctx.tick("splitting", t0)
    return kept


def _support(ctx: _Context, idx: np.ndarray) -> float:
    """The table's height under the points (what they stand on)."""
    c = np.nanmean(ctx.points[idx], axis=0)
    nx, ny, nz = ctx.plane.normal
    return float(-(ctx.plane.offset + nx * c[0] + ny * c[1]) / nz)


def _layer_split(ctx: _Context, seg: _Segment) -> list[_Segment]:
    p = ctx.points[seg.idx]
    cuts = layer_heights(p, ctx.config, seg.support_z, _MIN_PART_HEIGHT_M)
    if not cuts:
        return [seg]
    z = float(cuts[0])
    low, up = seg.idx[p[:, 2] < z], seg.idx[p[:, 2] >= z]
    if min(len(low), len(up)) < ctx.config.min_part_points:
        return [seg]
    return [_Segment(up, z, "layers"), _Segment(low, seg.support_z, "layers")]


def _measured(ctx: _Context, seg: _Segment) -> tuple[float, float, float]:
    p = ctx.points[seg.idx]
    lo, hi = np.percentile(p, 1, axis=0), np.percentile(p, 99, axis=0)
    return (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2] - seg.support_z))


def _hires(ctx: _Context, segs: list[_Segment]) -> tuple[np.ndarray, np.ndarray | None,
                                                          np.ndarray]:
    """Label and height images of the recognition view (1394 or Kinect), and its RGB."""
    if ctx._hires is not None:
        return ctx._hires
    b = ctx.bundle
    if b.hires is not None and b.hires_camera is not None and b.hires_to_base is not None \
            and b.camera_to_base is not None:
        lab = np.zeros(len(ctx.points), dtype=np.uint16)
        above = np.zeros(len(ctx.points), dtype=bool)
        for k, s in enumerate(segs):
            lab[s.idx] = k + 1
            above[s.idx] = True
        radius = _splat_radius(b)
        img, zimg = splat_mask(ctx.points[above], lab[above], b.hires_camera,
                               np.asarray(b.hires_to_base), radius_px=radius,
                               values=ctx.points[above, 2])
        ctx._hires = (img, zimg, np.asarray(b.hires))
    else:
        h, w = b.camera.shape
        img = np.zeros(h * w, dtype=np.uint16)
        zimg = np.full(h * w, np.nan, dtype=np.float32)
        for k, s in enumerate(segs):
            img[s.idx] = k + 1
            zimg[s.idx] = ctx.points[s.idx, 2]
        ctx._hires = (img.reshape(h, w), zimg.reshape(h, w), np.asarray(b.rgb))
    return ctx._hires


def _crop_box(mask: np.ndarray, margin: int) -> tuple[slice, slice] | None:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return None
    h, w = mask.shape
    return (slice(max(0, rows[0] - margin), min(h, rows[-1] + margin + 1)),
            slice(max(0, cols[0] - margin), min(w, cols[-1] + margin + 1)))


class _Recognizer:
    """Recognition of one region of the recognition view: SIFT features are extracted
    once for the region's crop; parts of it (the halves of a possible stack) are
    recognised from the features that fall inside them."""

    def __init__(self, library: Any, image: np.ndarray, mask: np.ndarray, margin: int):
        from pipeline.perception.features import extract_features
        from pipeline.perception.recognition import RecognitionConfig

        self.library = library
        self.config = RecognitionConfig()
        self.box = _crop_box(mask, margin)
        self.feats = None
        if self.box is not None:
            self.mask = mask[self.box]
            self.feats = extract_features(image[self.box], self.mask, self.config.features)

    def __call__(self, part: np.ndarray | None = None) -> Any:
        """The recognition of the whole region, or of ``part`` (a mask of the full view)."""
        from pipeline.perception.features import Features
        from pipeline.perception.recognition import recognize_features

        if self.feats is None or self.box is None:
            return None
        m = self.mask if part is None else part[self.box]
        feats = self.feats
        if part is not None:
            xy = np.floor(feats.points + 0.5).astype(np.int64)
            xy[:, 0] = np.clip(xy[:, 0], 0, m.shape[1] - 1)
            xy[:, 1] = np.clip(xy[:, 1], 0, m.shape[0] - 1)
            keep = m[xy[:, 1], xy[:, 0]]
            feats = Features(feats.points[keep], feats.responses[keep],
                             feats.descriptors[keep])
        rows, cols = np.flatnonzero(m.any(axis=1)), np.flatnonzero(m.any(axis=0))
        if len(rows) == 0:
            return None
        diag = float(np.hypot(rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1))
        return recognize_features(self.library, feats, diag, None, self.config)


def _name_segment(ctx: _Context, segs: list[_Segment], k: int,
                  ) -> tuple[list[_Segment], list[Any]]:
    """Recognise segment ``k``; a stack no library object explains is tried split."""
    seg = segs[k]
    lab, zimg, image = _hires(ctx, segs)
    mask = lab == k + 1
    run = _Recognizer(ctx.library, image, mask, ctx.config.crop_margin_px)
    rec = run()
    lib = ctx.library
    size = _measured(ctx, seg)
    tol = ctx.config.size_tolerance
    if rec is not None and rec.name is not None and size_consistent(
            size, lib.entry(rec.name).size_m, tol):
        return [seg], [rec]
    top = float(np.percentile(ctx.points[seg.idx, 2], 99))
    geometric = layer_heights(ctx.points[seg.idx], ctx.config, seg.support_z,
                              _MIN_PART_HEIGHT_M)
    candidate = getattr(rec, "candidate", None)
    # a stack is tried when the region looks like a library object of another height, or
    # when its height profile shows layers (not for every unrecognised region: costly)
    mismatch = candidate is not None and not size_consistent(
        size, lib.entry(candidate).size_m, tol)
    if (top - seg.support_z >= 2 * _MIN_PART_HEIGHT_M and zimg is not None
            and (mismatch or geometric)):
        first = [n for n in (candidate, getattr(rec, "runner_up", None)) if n]
        names = first + [n for n in lib.names if n not in first]
        heights = [lib.entry(n).size_m[2] for n in names]

        def guess(z: float, upper: bool) -> PartGuess | None:
            with np.errstate(invalid="ignore"):
                part = mask & ((zimg >= z) if upper else (zimg < z))
            r = run(part)
            if r is None or r.name is None:
                return None
            return PartGuess(r.name, float(r.score), float(lib.entry(r.name).size_m[2]))

        cut = recognition_split(seg.support_z, top, heights, geometric, guess,
                                min_part_height_m=_MIN_PART_HEIGHT_M, tolerance=tol,
                                max_candidates=_MAX_SPLIT_CANDIDATES)
        if cut is not None:
            z, up, low = cut
            pz = ctx.points[seg.idx, 2]
            a = _Segment(seg.idx[pz >= z], z, "recognition", up)
            b = _Segment(seg.idx[pz < z], seg.support_z, "recognition", low)
            return [a, b], [None, None]
    if rec is not None and rec.name is not None:
        ctx.rejections.append(Rejection(
            "recognition", f"{rec.name!r}", f"size filter: measured "
            f"{np.round(size, 3).tolist()} m, library {list(lib.entry(rec.name).size_m)} m "
            f"(tolerance {tol:g})"))
    return [seg], [rec]


def _confidence(rec: Any) -> float:
    score = float(getattr(rec, "score", 0.0))
    runner = float(getattr(rec, "runner_up_score", 0.0) or 0.0)
    return score / (score + runner) if score > 0 else 0.0


def perceive(bundle: SensorBundle, config: PerceptionConfig | None = None,
             library: Any = None) -> PerceptionFrame:
    """Perceive one frame without tracking (see the module docstring)."""
    return _perceive(bundle, config or PerceptionConfig(), library, None)


def perceive_points(points: np.ndarray, config: PerceptionConfig | None = None, *,
                    colours: np.ndarray | None = None, pose: np.ndarray | None = None,
                    stamp_ns: int = 0) -> PerceptionFrame:
    """Perceive an unorganised point cloud (``(N, 3)`` metres, NaN or all-zero rows are
    missing points; optical camera frame, or mapped to ``base_link`` by ``pose``).

    Without image structure there are no depth-edge splits and no recognition (objects
    are ``unknown``); ``labels`` and the objects' masks are ``(1, N)``, one per point.
    """
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    n = len(pts)
    if n == 0:
        raise PerceptionError("the point cloud is empty")
    rgb = (np.zeros((1, n, 3), np.uint8) if colours is None
           else np.asarray(colours, dtype=np.uint8).reshape(1, n, 3))
    from pipeline.perception.frame import PinholeCamera

    dummy = PinholeCamera(1.0, 1.0, 0.0, 0.0, n, 1)
    bundle = SensorBundle(stamp_ns, rgb, np.zeros((1, n), np.float32), dummy, pose)
    return _perceive(bundle, config or PerceptionConfig(), None, None, pts)


def _perceive(bundle: SensorBundle, config: PerceptionConfig, library: Any,
              tracker: Tracker | None, points: np.ndarray | None = None) -> PerceptionFrame:
    rejections: list[Rejection] = []
    timings: dict[str, float] = {}
    prep = _prepare(bundle, config, rejections, timings, points)
    if isinstance(prep, str):
        return _empty(bundle, prep, rejections, timings=timings,
                      frame="base_link" if bundle.camera_to_base is not None else "table")
    ctx = prep
    ctx.library = library
    segs = _segments(ctx)
    t0 = time.perf_counter()
    # boxes and tracking before recognition: tracked objects keep their names
    boxes = [_box(ctx, s) for s in segs]
    matched: list[Track | None] = (tracker.match(np.array([b[0] for b in boxes]),
                                                 np.array([b[1] for b in boxes]))
                                   if tracker is not None and boxes else [None] * len(segs))
    final: list[tuple[_Segment, Any, Track | None]] = []
    for k, seg in enumerate(segs):
        if matched[k] is not None:
            final.append((seg, matched[k].recognition, matched[k]))  # type: ignore[union-attr]
        elif library is None:
            final.append((seg, None, None))
        else:
            parts, recs = _name_segment(ctx, segs, k)
            final.extend((p, r, None) for p, r in zip(parts, recs, strict=True))
    t0 = ctx.tick("recognition", t0)
    objects, labels = _objects(ctx, final, tracker)
    kb_objects = [KBObject(o.id, o.name, o.categories, o.center, o.size, o.confidence)
                  for o in objects]
    rel_boxes = [Box(o.id, o.center, o.size) for o in objects]
    rel = spatial_relations(rel_boxes, overlap_margin=config.overlap_margin_m,
                            min_offset=config.min_offset_m)
    probs = relation_probabilities(rel_boxes, rel, temperature=config.relation_temperature_m,
                                   overlap_margin=config.overlap_margin_m)
    # a pair and its inverse share one probability: give each pair once (a < b)
    kb_probs: dict[Any, dict[tuple[int, int], float]] = {}
    for (r, a, b), p in probs.items():
        if a < b:
            kb_probs.setdefault(r, {})[(a, b)] = round(p, 6)
    kb = KnowledgeBase.create(kb_objects, rel, kb_probs)
    ctx.tick("relations", t0)
    return PerceptionFrame(
        bundle.stamp_ns, kb, ctx.plane, tuple(objects), tuple(ctx.rejections), labels,
        MappingProxyType({(r.value, a, b): round(p, 6) for (r, a, b), p in sorted(probs.items())}),
        frame="base_link" if bundle.camera_to_base is not None else "table",
        reason="" if objects else "no object on the table",
        timings=MappingProxyType(dict(ctx.timings)))


def _box(ctx: _Context, seg: _Segment) -> tuple[np.ndarray, np.ndarray]:
    """Centre and extents of a segment's box, its bottom on what it stands on."""
    p = ctx.points[seg.idx]
    lo = np.percentile(p, 0.5, axis=0)
    hi = np.percentile(p, 99.5, axis=0)
    lo[2] = min(lo[2], seg.support_z)
    return (lo + hi) / 2, hi - lo


def _objects(ctx: _Context, final: list[tuple[_Segment, Any, Track | None]],
             tracker: Tracker | None) -> tuple[list[PerceivedObject], np.ndarray]:
    boxes = [_box(ctx, s) for s, _, _ in final]
    if not boxes:
        return [], np.zeros(ctx.bundle.camera.shape, dtype=np.uint16)
    centers = np.array([b[0] for b in boxes])
    sizes = np.array([b[1] for b in boxes])
    order = paper_order(centers, sizes)
    ids: list[int] = [0] * len(final)
    tracked = {t.id for _, _, t in final if t is not None}
    fresh = [i for i in order if final[i][2] is None]
    if tracker is not None:
        new_ids = [i for i in tracker.next_ids(len(fresh) + len(tracked)) if i not in tracked]
    else:
        new_ids = list(range(1, len(fresh) + 1))
    for i in order:
        t = final[i][2]
        ids[i] = t.id if t is not None else new_ids.pop(0)
    h, w = ctx.bundle.camera.shape
    labels = np.zeros(h * w, dtype=np.uint16)
    lib = ctx.library
    hires_lab = _hires_labels(ctx, final, ids)
    objs: list[PerceivedObject] = []
    seen: list[Track] = []
    for i in order:
        seg, rec, track = final[i]
        name, conf = UNKNOWN, 0.0
        cats: tuple[str, ...] = ()
        if track is not None:
            name, cats, conf = track.name, track.categories, track.confidence
        elif seg.guess is not None and lib is not None:
            name, cats, conf = seg.guess.name, lib.entry(seg.guess.name).categories, 1.0
        elif rec is not None and rec.name is not None and lib is not None and size_consistent(
                _measured(ctx, seg), lib.entry(rec.name).size_m, ctx.config.size_tolerance):
            name, cats, conf = rec.name, tuple(rec.categories), _confidence(rec)
        labels[seg.idx] = ids[i]
        c, s = boxes[i]
        pts = ctx.points[seg.idx]
        mask = np.zeros(h * w, dtype=bool)
        mask[seg.idx] = True
        hmask = None if hires_lab is None else hires_lab == ids[i]
        objs.append(PerceivedObject(
            ids[i], name, tuple(cats), _vec(c), _vec(s), _vec(pts.mean(axis=0)), len(seg.idx),
            mask.reshape(h, w), hmask, rec, conf, seg.split_by))
        seen.append(Track(ids[i], c, s, name, tuple(cats), conf, rec))
    if tracker is not None:
        tracker.update(seen)
    objs.sort(key=lambda o: o.id)
    return objs, labels.reshape(h, w)


def _hires_labels(ctx: _Context, final: list[tuple[_Segment, Any, Track | None]],
                  ids: list[int]) -> np.ndarray | None:
    """The objects' ids painted into the 1394 image (z-buffered), when there is one."""
    b = ctx.bundle
    if b.hires is None or b.hires_camera is None or b.hires_to_base is None \
            or b.camera_to_base is None:
        return None
    idx = np.concatenate([s.idx for s, _, _ in final])
    lab = np.concatenate([np.full(len(s.idx), ids[i], dtype=np.uint16)
                          for i, (s, _, _) in enumerate(final)])
    radius = _splat_radius(b)
    img, _ = splat_mask(ctx.points[idx], lab, b.hires_camera, np.asarray(b.hires_to_base),
                        radius_px=radius)
    return img


def _splat_radius(b: SensorBundle) -> int:
    """Pixels each Kinect point covers around its projection in the 1394 image: the
    points are about ``f_1394 / f_kinect`` pixels apart there (at similar distances)."""
    ratio = float(b.hires_camera.fx) / float(b.camera.fx) if b.hires_camera else 1.0
    return max(1, int(np.ceil((ratio - 1) / 2)))


def _vec(a: np.ndarray) -> tuple[float, float, float]:
    return (round(float(a[0]), 6), round(float(a[1]), 6), round(float(a[2]), 6))


@dataclass(slots=True)
class Perceiver:
    """Perception over a sequence of frames of a static scene, with tracking."""

    config: PerceptionConfig = field(default_factory=PerceptionConfig)
    library: Any = None
    _tracker: Tracker | None = None

    def __post_init__(self) -> None:
        self._tracker = Tracker(self.config.track_distance_m, self.config.track_size_change)

    def step(self, bundle: SensorBundle) -> PerceptionFrame:
        return _perceive(bundle, self.config, self.library, self._tracker)

    def reset(self) -> None:
        self._tracker = Tracker(self.config.track_distance_m, self.config.track_size_change)
