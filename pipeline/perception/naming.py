"""Naming objects: recognition on the recognition view, and stacks split by recognition.

The recognition view is the 1394 image when the bundle has one (the objects' points are
projected into it with a z-buffer, so each object's mask there excludes what hides it),
else the Kinect colour image. Each region's SIFT features are extracted once
(:class:`RegionRecognizer`); the halves of a possible stack are recognised from the
features inside them (:func:`pipeline.perception.split.recognition_split`).

A region the 1394 view leaves unknown is recognised again on the Kinect colour image (the
two cameras see the table from different places: what one sees hidden behind a nearer
object, or too little of, the other may see); the result with more verified matches is
kept. Before that, the region is tried once more on the 1394 image with the pixels
inside its outline that no object's point reaches (:func:`unseen_hull`: what a nearer
object hid from the Kinect); a part of a stack that the 1394 view leaves unnamed is
tried on the Kinect image too. Each view's intrinsics go with it, so that matches are
verified by the object's 3D pose, and the region's (or part's) colour histogram, so that
colour may confirm a weak match (``recognition.md``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pipeline.perception.frame import Rejection, splat_radius
from pipeline.perception.geometry import splat_mask
from pipeline.perception.masks import fill_dropouts_idx
from pipeline.perception.split import (
    PartGuess,
    layer_heights,
    recognition_split,
    size_consistent,
)
from pipeline.perception.stages import (
    MIN_PART_HEIGHT_M,
    Context,
    Segment,
    measured_size,
    object_box,
)

__all__ = ["RegionRecognizer", "confidence", "name_segment", "recognition_view",
           "unseen_hull"]

_MAX_SPLIT_CANDIDATES = 6
"""Cut heights a recognition split tries at most (the likeliest first)."""

def _close_holes(labels: np.ndarray, zimg: np.ndarray | None, n: int, size: int,
                 ) -> np.ndarray:
    """Each region's holes in the view (pixels where the Kinect had no reading: dark
    print, shiny metal) closed morphologically, where no other region claims the pixel;
    the height image takes the nearest painted height (a dilation).

    Each region is worked on in its bounding box grown by ``size`` pixels: a closing with
    a ``size`` x ``size`` kernel changes nothing farther than half a kernel from the
    region, and what it reads there lies within a whole kernel, so the result is the
    same as on the whole image (the reference in the tests), for a fraction of the work.
    """
    import cv2
    from scipy import ndimage

    kernel = np.ones((size, size), np.uint8)
    out = labels.copy()
    h, w = labels.shape
    for k, box in enumerate(ndimage.find_objects(labels, max_label=n), start=1):
        if box is None:
            continue
        crop = (slice(max(0, box[0].start - size), min(h, box[0].stop + size)),
                slice(max(0, box[1].start - size), min(w, box[1].stop + size)))
        m = (labels[crop] == k).astype(np.uint8)
        closed = cv2.morphologyEx(m, cv2.MORPH_CLOSE, kernel).astype(bool)
        window = out[crop]
        new = closed & (window == 0)
        window[new] = k
        if zimg is not None and new.any():
            zwin = zimg[crop]
            zk = np.where(m.astype(bool), zwin, -np.inf).astype(np.float32)
            zwin[new] = cv2.dilate(zk, kernel)[new]
    return out


def view_intrinsics(ctx: Context) -> tuple[float, float, float, float]:
    """``(fx, fy, cx, cy)`` of the recognition view (:func:`recognition_view`)."""
    b = ctx.bundle
    cam = b.camera
    if b.hires is not None and b.hires_camera is not None and b.hires_to_base is not None \
            and b.camera_to_base is not None:
        cam = b.hires_camera
    return (float(cam.fx), float(cam.fy), float(cam.cx), float(cam.cy))


def _kinect_view(ctx: Context, seg: Segment) -> tuple[np.ndarray, np.ndarray,
                                                      tuple[float, float, float, float]]:
    """The Kinect colour image, the segment's mask in it (its pixels and the depth holes
    inside their outline, as the object's mask) and the Kinect's intrinsics."""
    b = ctx.bundle
    mask, _ = fill_dropouts_idx(seg.idx, ctx.depth)
    cam = b.camera
    return np.asarray(b.rgb), mask, (float(cam.fx), float(cam.fy), float(cam.cx),
                                     float(cam.cy))


def recognition_view(ctx: Context, segs: list[Segment]) -> tuple[np.ndarray, np.ndarray | None,
                                                          np.ndarray]:
    """Label and height images of the recognition view (1394 or Kinect), and its RGB."""
    if ctx.view is not None:
        return ctx.view
    b = ctx.bundle
    if b.hires is not None and b.hires_camera is not None and b.hires_to_base is not None \
            and b.camera_to_base is not None:
        lab = np.zeros(len(ctx.points), dtype=np.uint16)
        above = np.zeros(len(ctx.points), dtype=bool)
        for k, s in enumerate(segs):
            lab[s.idx] = k + 1
            above[s.idx] = True
        radius = splat_radius(b)
        img, zimg = splat_mask(ctx.points[above], lab[above], b.hires_camera,
                               np.asarray(b.hires_to_base), radius_px=radius,
                               values=ctx.points[above, 2])
        ctx.view = (_close_holes(img, zimg, len(segs), 2 * radius + 3), zimg,
                    np.asarray(b.hires))
    else:
        h, w = b.camera.shape
        img = np.zeros(h * w, dtype=np.uint16)
        zimg = np.full(h * w, np.nan, dtype=np.float32)
        for k, s in enumerate(segs):
            img[s.idx] = k + 1
            zimg[s.idx] = ctx.points[s.idx, 2]
        ctx.view = (img.reshape(h, w), zimg.reshape(h, w), np.asarray(b.rgb))
    return ctx.view


def unseen_hull(labels: np.ndarray, label: int, margin: int) -> np.ndarray:
    """Region ``label`` of the 1394 view's label image as the 1394 camera shows it: its
    pixels, and the pixels within their convex hull that no object's point reaches.

    The view's labels are the Kinect's points projected into the 1394 camera, so a
    region holds only what the *Kinect* saw of the object. The two cameras see the table
    from different places: a nearer object hides from the Kinect a part of the object
    that the 1394 camera sees (the label of a can beside the box in front of it), and
    dark print or shiny metal leaves depth holes. Those pixels take no label; inside the
    region's outline they are the object's surface (objects on a table are convex, or
    nearly), so recognition gets them back. Pixels another region claims stay out (what
    hides the object in the 1394 view). ``margin``: pixels around the region's bounding
    box worked on (any ``>= 0``: the hull lies within the box)."""
    mask = labels == label
    box = _crop_box(mask, margin)
    if box is None:
        return mask
    import cv2

    sub = mask[box]
    ys, xs = np.nonzero(sub)
    if len(xs) < 3:
        return mask
    hull = cv2.convexHull(np.stack([xs, ys], axis=1).astype(np.int32))
    filled = np.zeros(sub.shape, np.uint8)
    cv2.fillConvexPoly(filled, hull, 1)
    out = mask.copy()
    out[box] |= filled.astype(bool) & (labels[box] == 0)
    return out


def _crop_box(mask: np.ndarray, margin: int) -> tuple[slice, slice] | None:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0:
        return None
    h, w = mask.shape
    return (slice(max(0, rows[0] - margin), min(h, rows[-1] + margin + 1)),
            slice(max(0, cols[0] - margin), min(w, cols[-1] + margin + 1)))


class RegionRecognizer:
    """Recognition of one region of the recognition view: SIFT features are extracted
    once for the region's crop; parts of it (the halves of a possible stack) are
    recognised from the features that fall inside them, with their own colours."""

    def __init__(self, library: Any, image: np.ndarray, mask: np.ndarray, margin: int,
                 camera: tuple[float, float, float, float] | None = None):
        from pipeline.perception.features import extract_features
        from pipeline.perception.recognition import RecognitionConfig

        self.library = library
        self.config = RecognitionConfig()
        self.box = _crop_box(mask, margin)
        self.feats = None
        self.camera = None
        self.crop: np.ndarray | None = None
        self.hsv: np.ndarray | None = None  # the crop in HSV, once a colour is asked for
        if self.box is not None:
            if camera is not None:  # the crop's intrinsics: the principal point moves
                fx, fy, cx, cy = camera
                self.camera = (fx, fy, cx - self.box[1].start, cy - self.box[0].start)
            self.mask = mask[self.box]
            self.crop = image[self.box]
            self.feats = extract_features(self.crop, self.mask, self.config.features)

    def __call__(self, part: np.ndarray | None = None) -> Any:
        """The recognition of the whole region, or of ``part`` (a mask of the full view)."""
        from pipeline.perception.colour import hsv_histogram, to_hsv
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
        colour = None
        if getattr(self.library, "colours", None) is not None and self.crop is not None:
            if self.hsv is None:
                self.hsv = to_hsv(self.crop)
            colour = hsv_histogram(self.hsv, m)
        return recognize_features(self.library, feats, diag, None, self.config,
                                  camera=self.camera, colour=colour)


def name_segment(ctx: Context, segs: list[Segment], k: int,
                  ) -> tuple[list[Segment], list[Any]]:
    """Recognise segment ``k``; a stack no library object explains is tried split."""
    seg = segs[k]
    lab, zimg, image = recognition_view(ctx, segs)
    mask = lab == k + 1
    run = RegionRecognizer(ctx.library, image, mask, ctx.config.crop_margin_px,
                           view_intrinsics(ctx))
    rec = run()
    hires = image is not ctx.bundle.rgb
    if (rec is None or rec.name is None) and hires:
        # what the Kinect did not see of it, inside its outline (see unseen_hull)
        seen = unseen_hull(lab, k + 1, ctx.config.crop_margin_px)
        if np.count_nonzero(seen) > np.count_nonzero(mask):
            other = RegionRecognizer(ctx.library, image, seen, ctx.config.crop_margin_px,
                                     view_intrinsics(ctx))()
            if other is not None and (rec is None or other.score > rec.score):
                rec = other
    if (rec is None or rec.name is None) and hires:
        # the 1394 view left it unknown: the Kinect sees the table from elsewhere
        kimg, kmask, kcam = _kinect_view(ctx, seg)
        other = RegionRecognizer(ctx.library, kimg, kmask, ctx.config.crop_margin_px, kcam)()
        if other is not None and (rec is None or other.score > rec.score):
            rec = other
    lib = ctx.library
    size = measured_size(ctx, seg)
    tol = ctx.config.size_tolerance
    fits = rec is not None and rec.name is not None and size_consistent(
        size, lib.entry(rec.name).size_m, tol)
    # within the size filter's tolerance, but taller than the object by a whole part: the
    # object may carry another (the top of a stack the image's border cuts off)
    taller = fits and size[2] - lib.entry(rec.name).size_m[2] >= MIN_PART_HEIGHT_M
    if fits and not taller:
        return [seg], [rec]
    top = float(np.percentile(ctx.points[seg.idx, 2], 99))
    geometric = layer_heights(ctx.points[seg.idx], ctx.config, seg.support_z,
                              MIN_PART_HEIGHT_M)
    candidate = getattr(rec, "candidate", None)
    # a stack is tried when the region looks like a library object of another height, or
    # when its height profile shows layers (not for every unrecognised region: costly)
    mismatch = candidate is not None and not size_consistent(
        size, lib.entry(candidate).size_m, tol)
    if (top - seg.support_z >= 2 * MIN_PART_HEIGHT_M and zimg is not None
            and (mismatch or geometric or taller)):
        first = [n for n in (candidate, getattr(rec, "runner_up", None)) if n]
        names = first + [n for n in lib.names if n not in first]
        heights = [lib.entry(n).size_m[2] for n in names]
        # a verified name the size filter rejected (or that leaves a part over): that
        # object is one end of a stack
        expected = (PartGuess(rec.name, float(rec.score), float(lib.entry(rec.name).size_m[2]))
                    if rec is not None and rec.name is not None else None)
        parts = _stack_parts(ctx, seg, mask, zimg, run, top, geometric, heights, expected,
                             levels=2)
        if parts is not None:
            return parts, [_kinect_part(ctx, p) if p.guess is None else None for p in parts]
    if fits:
        return [seg], [rec]
    if rec is not None and rec.name is not None:
        ctx.rejections.append(Rejection(
            "recognition", f"{rec.name!r}", f"size filter: measured "
            f"{np.round(size, 3).tolist()} m, library {list(lib.entry(rec.name).size_m)} m "
            f"(tolerance {tol:g})"))
    return [seg], [rec]


def _kinect_part(ctx: Context, part: Segment) -> Any:
    """The recognition of a stack's part that the recognition view left unnamed, on the
    Kinect colour image (its own pixels there; ``None`` without a second view): the
    1394 view may cut it off at its border or see it hidden, and the Kinect sees the
    table from elsewhere. A name goes through the size filter like any other."""
    if ctx.bundle.hires is None or len(part.idx) == 0:
        return None
    kimg, kmask, kcam = _kinect_view(ctx, part)
    return RegionRecognizer(ctx.library, kimg, kmask, ctx.config.crop_margin_px, kcam)()


_BORDER_ROWS = 2
"""A region whose Kinect pixels reach into this many rows at the image's top has its top
cut off by the border (the camera looks down at the table: the upper border is where tall
objects leave the view)."""


def top_clipped(ctx: Context, seg: Segment) -> bool:
    """Whether the image's upper border cuts off the segment's top (an organised frame
    only: an unorganised cloud has no border)."""
    if not ctx.organised or len(seg.idx) == 0:
        return False
    return int(np.min(seg.idx)) < _BORDER_ROWS * ctx.depth.shape[1]


def _stack_parts(ctx: Context, seg: Segment, mask: np.ndarray, zimg: np.ndarray,
                 run: RegionRecognizer, top: float, geometric: list[float],
                 heights: list[float], expected: PartGuess | None, levels: int,
                 parent: tuple[np.ndarray, np.ndarray] | None = None,
                 ) -> list[Segment] | None:
    """``seg`` cut into the objects of a stack by recognition
    (:func:`pipeline.perception.split.recognition_split` on the heights ``seg.support_z``
    to ``top``, the parts recognised within ``mask`` of the recognition view), top part
    first, or ``None``; a part taller than the object it is named by a whole part
    (``MIN_PART_HEIGHT_M``) is cut once more (``levels``: the most objects of a stack
    less one), so that a stack of three comes out as three: when the image's border cuts
    off the top, or when the whole is taller than its two named objects by a whole part
    (else the excess is the first cut's slack)."""
    lib = ctx.library
    tol = ctx.config.size_tolerance

    def part(z: float, upper: bool) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return mask & ((zimg >= z) if upper else (zimg < z))

    def guess(z: float, upper: bool) -> PartGuess | None:
        r = run(part(z, upper))
        if r is None or r.name is None:
            return None
        return PartGuess(r.name, float(r.score), float(lib.entry(r.name).size_m[2]))

    top_seen = not top_clipped(ctx, seg)
    cut = recognition_split(seg.support_z, top, heights, geometric, guess,
                            min_part_height_m=MIN_PART_HEIGHT_M, tolerance=tol,
                            max_candidates=_MAX_SPLIT_CANDIDATES, expected=expected,
                            top_seen=top_seen)
    if cut is None:
        return None
    z, up, low = cut
    pz = ctx.points[seg.idx, 2]
    above, below = pz >= z, pz < z
    # (both parts must hold points: the front row may hide a region's lower part)
    if min(np.count_nonzero(above), np.count_nonzero(below)) < ctx.config.min_part_points:
        return None
    whole = object_box(ctx, seg) if parent is None else parent
    a = Segment(seg.idx[above], z, "recognition", up, parent=whole)
    b = Segment(seg.idx[below], seg.support_z, "recognition", low, parent=whole)
    if levels <= 1:
        return [a, b]
    if top_seen:
        # a whole seen from bottom to top that its two objects explain holds no third
        # (the cut may sit a little off, within the tolerance, leaving one part "taller")
        span = top - seg.support_z
        named = ((up.height_m if up is not None else top - z)
                 + (low.height_m if low is not None else z - seg.support_z))
        if span - named < MIN_PART_HEIGHT_M:
            return [a, b]
    out: list[Segment] = []
    for piece, name, upper, ptop in ((a, up, True, top), (b, low, False, z)):
        more = None
        if name is not None and (ptop - piece.support_z) - name.height_m >= MIN_PART_HEIGHT_M:
            more = _stack_parts(ctx, piece, part(z, upper), zimg, run, ptop, [], [], name,
                                levels - 1, whole)
        out.extend(more if more is not None else [piece])
    return out


def confidence(rec: Any) -> float:
    score = float(getattr(rec, "score", 0.0))
    runner = float(getattr(rec, "runner_up_score", 0.0) or 0.0)
    return score / (score + runner) if score > 0 else 0.0


