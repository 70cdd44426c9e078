"""Knowledge bases from the simulation's ground truth (``/sim/ground_truth``).

The ground truth gives every object's box (centre, rotation, extents); the KB the robot
would build with perfect perception is those objects, as axis-aligned boxes in
``base_link``, related by the perception stage's spatial relations. Replays use it as the
reference that perception's KB is checked against, and to run language and planning on a
recording before perception is in the loop.
"""

from __future__ import annotations

import numpy as np

from pipeline.kb import KBObject, KnowledgeBase
from pipeline.perception import build_kb
from recorder.samples import GroundTruth, GroundTruthObject

__all__ = ["aabb_size", "kb_from_ground_truth"]


def aabb_size(obj: GroundTruthObject) -> tuple[float, float, float]:
    """Extents of the axis-aligned box around ``obj``'s (possibly rotated) box."""
    x, y, z, w = obj.rotation
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    ext = np.abs(rot) @ np.asarray(obj.size, dtype=float)
    return (float(ext[0]), float(ext[1]), float(ext[2]))


def kb_from_ground_truth(gt: GroundTruth, *, overlap_margin: float = 0.0,
                         min_offset: float = 0.0) -> KnowledgeBase:
    """The ground-truth KB of one frame (see :func:`pipeline.perception.build_kb`)."""
    objects = [KBObject(o.id, o.name, tuple(o.categories), o.position, aabb_size(o))
               for o in gt.objects]
    return build_kb(objects, overlap_margin=overlap_margin, min_offset=min_offset)
