"""Knowledge bases from the simulation's ground truth (``/sim/ground_truth``).

The ground truth gives every object's box (centre, rotation, extents, shape); the KB the
robot would build with perfect perception is those objects, as axis-aligned boxes in
``base_link``, related by the perception stage's spatial relations. Replays use it as the
reference that perception's KB is checked against, and to run language and planning on a
recording before perception is in the loop; :mod:`replay.scenes` takes the same path from
a simulated scene (``scene.ground_truth_objects()``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from pipeline.kb import KBObject, KnowledgeBase
from pipeline.perception import build_kb
from recorder.samples import GroundTruth, GroundTruthObject
from sim.poses import quaternion_matrix

__all__ = ["ROUND_SHAPES", "aabb_size", "kb_from_ground_truth", "kb_from_objects"]

ROUND_SHAPES = frozenset({"bottle", "can"})
"""Shapes whose ground-truth box holds a cylinder (diameter, diameter, height)."""


def aabb_size(obj: GroundTruthObject) -> tuple[float, float, float]:
    """Extents of the axis-aligned box around ``obj`` under its full rotation.

    A box's corners give ``|R| @ size``; a bottle or a can is a cylinder along its z axis
    ``a = R e_z``, whose extent along axis ``i`` is ``h |a_i| + d sqrt(1 - a_i^2)`` (an
    upright one: ``(d, d, h)`` whatever its yaw).
    """
    rot = quaternion_matrix(obj.rotation)
    sx, sy, sz = (float(v) for v in obj.size)
    if obj.shape in ROUND_SHAPES:
        axis = rot[:, 2]
        diameter = max(sx, sy)
        ext = [sz * abs(float(a)) + diameter * math.sqrt(max(0.0, 1.0 - float(a) ** 2))
               for a in axis]
        return (ext[0], ext[1], ext[2])
    box = np.abs(rot) @ np.array([sx, sy, sz])
    return (float(box[0]), float(box[1]), float(box[2]))


def kb_from_objects(objects: Iterable[GroundTruthObject], *, overlap_margin: float = 0.0,
                    min_offset: float = 0.0) -> KnowledgeBase:
    """The KB of ground-truth objects (see :func:`pipeline.perception.build_kb`)."""
    kb_objects = [KBObject(o.id, o.name, tuple(o.categories), o.position, aabb_size(o))
                  for o in objects]
    return build_kb(kb_objects, overlap_margin=overlap_margin, min_offset=min_offset)


def kb_from_ground_truth(gt: GroundTruth, *, overlap_margin: float = 0.0,
                         min_offset: float = 0.0) -> KnowledgeBase:
    """The ground-truth KB of one frame (see :func:`pipeline.perception.build_kb`)."""
    return kb_from_objects(gt.objects, overlap_margin=overlap_margin, min_offset=min_offset)
