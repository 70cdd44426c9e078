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
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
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
    splat_radius,
)
from pipeline.perception.geometry import column_mean, splat_pixels, take_rows
from pipeline.perception.masks import fill_dropouts_idx
from pipeline.perception.naming import confidence, name_segment, top_clipped
from pipeline.perception.relations import Box, relation_probabilities, spatial_relations
from pipeline.perception.split import size_consistent
from pipeline.perception.stages import (
    Context,
    Segment,
    empty_frame,
    measured_size,
    object_box,
    prepare,
    segment_points,
    segments,
    vec3,
)
from pipeline.perception.tracking import Track, Tracker, paper_order

__all__ = ["UNKNOWN", "Perceiver", "perceive", "perceive_points"]

UNKNOWN = "unknown"
"""The name of an object recognition could not name (it keeps its geometry)."""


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
    prep = prepare(bundle, config, rejections, timings, points)
    if isinstance(prep, str):
        return empty_frame(bundle, prep, rejections, timings=timings,
                      frame="base_link" if bundle.camera_to_base is not None else "table")
    ctx = prep
    ctx.library = library
    segs = segments(ctx)
    t0 = time.process_time()
    # boxes and tracking before recognition: tracked objects keep their names
    boxes = [object_box(ctx, s) for s in segs]
    matched: list[Track | None] = (tracker.match(np.array([b[0] for b in boxes]),
                                                 np.array([b[1] for b in boxes]))
                                   if tracker is not None and boxes else [None] * len(segs))
    final: list[tuple[Segment, Any, Track | None]] = []
    for k, seg in enumerate(segs):
        track = matched[k]
        stack = (tracker.match_parent(*boxes[k]) if tracker is not None and track is None
                 else [])
        if track is not None:
            final.append((seg, track.recognition, track))
        elif len(stack) >= 2:  # a stack split before: cut it where it was cut, no recognition
            rest = seg.idx
            for t in stack[:-1]:
                pz = ctx.points[rest, 2]
                final.append((Segment(rest[pz >= t.support_z], t.support_z, "tracking",
                                      parent=t.parent), t.recognition, t))
                rest = rest[pz < t.support_z]
            last = stack[-1]
            final.append((Segment(rest, seg.support_z, "tracking", parent=last.parent),
                          last.recognition, last))
        elif library is None:
            final.append((seg, None, None))
        else:
            parts, recs = name_segment(ctx, segs, k)
            final.extend((p, r, None) for p, r in zip(parts, recs, strict=True))
    t0 = ctx.tick("recognition", t0)
    objects, labels = _objects(ctx, final, tracker)
    t0 = ctx.tick("masks", t0)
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


def _objects(ctx: Context, final: list[tuple[Segment, Any, Track | None]],
             tracker: Tracker | None) -> tuple[list[PerceivedObject], np.ndarray]:
    boxes = [object_box(ctx, s) for s, _, _ in final]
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
    labels2d = np.zeros((h, w), dtype=np.uint16)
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
                measured_size(ctx, seg), lib.entry(rec.name).size_m, ctx.config.size_tolerance,
                not top_clipped(ctx, seg)):
            name, cats, conf = rec.name, tuple(rec.categories), confidence(rec)
        c, s = boxes[i]
        pts = segment_points(ctx, seg)
        if ctx.organised:
            mask, (y0, y1, x0, x1) = fill_dropouts_idx(seg.idx, ctx.depth)
        else:
            mask = np.zeros((h, w), dtype=bool)
            mask.reshape(-1)[seg.idx] = True
            y0, y1, x0, x1 = 0, h, 0, w
        sub, lsub = mask[y0:y1, x0:x1], labels2d[y0:y1, x0:x1]
        lsub[sub & (lsub == 0)] = ids[i]
        hmask = None if hires_lab is None else partial(hires_lab, ids[i])
        objs.append(PerceivedObject(
            ids[i], name, tuple(cats), vec3(c), vec3(s), vec3(column_mean(pts)), len(seg.idx),
            mask, hmask, rec, conf, seg.split_by))
        seen.append(Track(ids[i], c, s, name, tuple(cats), conf, rec, parent=seg.parent,
                          support_z=seg.support_z))
    if tracker is not None:
        tracker.update(seen)
    objs.sort(key=lambda o: o.id)
    return objs, labels2d


def _hires_labels(ctx: Context, final: list[tuple[Segment, Any, Track | None]],
                  ids: list[int]) -> Callable[[int], np.ndarray] | None:
    """The objects' ids painted into the 1394 image (z-buffered), when there is one: the
    mask of an id, as a function (the painting is done when the first mask is asked
    for: most frames' 1394 masks are never read)."""
    b = ctx.bundle
    if b.hires is None or b.hires_camera is None or b.hires_to_base is None \
            or b.camera_to_base is None:
        return None
    parts = [s.idx for s, _, _ in final]
    points = ctx.points
    cam, pose, radius = b.hires_camera, np.asarray(b.hires_to_base), splat_radius(b)
    shape = cam.shape
    painted_by_id: list[tuple[np.ndarray, np.ndarray]] = []

    def painted() -> tuple[np.ndarray, np.ndarray]:
        if not painted_by_id:
            lab = np.concatenate([np.full(len(p), ids[i], dtype=np.uint16)
                                  for i, p in enumerate(parts)])
            pts = take_rows(points, np.concatenate(parts))
            pix, plab, _ = splat_pixels(pts, lab, cam, pose, radius_px=radius)
            # each object's mask from one sort of the painted pixels (not a pass over
            # the whole image per object)
            order = np.argsort(plab, kind="stable")
            painted_by_id.append((pix[order], plab[order]))
        return painted_by_id[0]

    def mask_of(obj_id: int) -> np.ndarray:
        pix, plab = painted()
        a, z = np.searchsorted(plab, (obj_id, obj_id + 1))
        m = np.zeros(shape[0] * shape[1], dtype=bool)
        m[pix[a:z]] = True
        return m.reshape(shape)

    return mask_of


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
