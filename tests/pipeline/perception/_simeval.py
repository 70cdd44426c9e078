"""Perception against the simulator's ground truth on random scenes (tests, benchmark).

For a scene, the Kinect frame and the 1394 image are rendered by the ``sim`` source and
turned into a bundle by the replay; perception never sees the ground truth. Scoring:

- a ground-truth object is *visible* with at least ``min_visible_px`` pixels in the
  instance mask; *isolated* when it is not stacked (it stands on the table, nothing on
  it) and no other object's box is within ``touch_m`` of its box;
- a perceived object *matches* the ground-truth object its mask overlaps most when the
  masks' IoU is at least 0.5; recall is over the visible isolated objects;
- a *phantom* is a perceived object whose pixels are mostly (> 50 %) not on any object;
- relations: the perceived pairs mapped to ground-truth ids through the matches, against
  the ground-truth KB (the boxes of ``/sim/ground_truth`` through the same relations
  module), over all pairs of matched objects: precision, recall, F1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.kb import Relation


@dataclass(frozen=True, slots=True)
class SceneScore:
    isolated: int
    isolated_found: int
    phantoms: int
    rel_tp: int
    rel_fp: int
    rel_fn: int
    objects: int
    perceived: int


def scene_bundle(scene_seed: int, n_objects: int, hires: bool = True):
    """``(bundle, ground truth)`` of ``sim.random_scene(scene_seed, n_objects)`` (without
    the 1394 image unless ``hires``: its render is the slow part)."""
    from replay.sensors import bundle_from_samples
    from sim import random_scene
    from sim.source import SimSource

    src = SimSource(random_scene(scene_seed, n_objects))
    rgb, depth, gt = src.kinect_frame(0)
    bundle = bundle_from_samples(rgb, depth, src.kinect_calibration(0), src.transforms(0),
                                 src.camera1394_frame(0) if hires else None,
                                 src.camera1394_calibration(0) if hires else None)
    return bundle, gt


def score(frame, gt, *, min_visible_px: int = 200, touch_m: float = 0.01) -> SceneScore:
    from replay.groundtruth import aabb_size, kb_from_ground_truth

    mask = gt.instance_mask
    ids, counts = np.unique(mask[mask > 0], return_counts=True)
    visible = {int(i) for i, c in zip(ids, counts, strict=True) if c >= min_visible_px}
    objs = {o.id: o for o in gt.objects}
    boxes = {o.id: (np.asarray(o.position), np.asarray(aabb_size(o))) for o in gt.objects}
    carrying = {o.supported_by for o in gt.objects if o.supported_by is not None}

    def touching(i: int) -> bool:
        ci, si = boxes[i]
        for j, (cj, sj) in boxes.items():
            if j != i and np.all(np.abs(ci - cj) - (si + sj) / 2 < touch_m):
                return True
        return False

    isolated = {i for i in visible if objs[i].supported_by is None and i not in carrying
                and not touching(i)}
    match: dict[int, int] = {}  # perceived id -> gt id
    phantoms = 0
    for o in frame.objects:
        m = o.mask
        on = mask[m]
        if (on == 0).mean() > 0.5:
            phantoms += 1
            continue
        g = int(np.bincount(on[on > 0]).argmax())
        gm = mask == g
        iou = (gm & m).sum() / max(1, (gm | m).sum())
        if iou >= 0.5:
            match[o.id] = g
    found = set(match.values())
    ref = kb_from_ground_truth(gt)
    matched_gt = sorted(found)
    tp = fp = fn = 0
    for r in Relation:
        mine = {(match[a], match[b]) for a, b in frame.kb.relations[r]
                if a in match and b in match}
        truth = {(a, b) for a, b in ref.relations[r] if a in found and b in found}
        tp += len(mine & truth)
        fp += len(mine - truth)
        fn += len(truth - mine)
    del matched_gt
    return SceneScore(len(isolated), len(isolated & found), phantoms, tp, fp, fn,
                      len(gt.objects), len(frame.objects))


def totals(scores: list[SceneScore]) -> dict[str, float]:
    iso = sum(s.isolated for s in scores)
    found = sum(s.isolated_found for s in scores)
    tp = sum(s.rel_tp for s in scores)
    fp = sum(s.rel_fp for s in scores)
    fn = sum(s.rel_fn for s in scores)
    p = tp / (tp + fp) if tp + fp else 1.0
    r = tp / (tp + fn) if tp + fn else 1.0
    return {"scenes": len(scores), "isolated": iso, "recall": found / iso if iso else 1.0,
            "phantoms": sum(s.phantoms for s in scores), "relation_precision": p,
            "relation_recall": r, "relation_f1": 2 * p * r / (p + r) if p + r else 0.0}
