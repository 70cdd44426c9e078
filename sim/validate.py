"""Validation of a whole scene: what no single record can check on its own.

:func:`validate_scene` runs when a :class:`~sim.scene.SceneSpec` is constructed: unique
ids, existing and acyclic stacking, nothing standing on a bottle's neck, dialogue in time
order, the table inside the room and off the robot, every object on the table top or over
the object it stands on, and no two objects overlapping. The first violation raises a
:class:`~sim.errors.SceneError` naming the object (``objects[i] (id N, 'name')``) and the
field.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim.errors import SceneError
from sim.objects import Shape
from sim.world import (
    TOUCH_M,
    ObjectSpec,
    ResolvedObject,
    footprint_corners,
    footprints_overlap,
    point_in_footprint,
    resolve_objects,
)

if TYPE_CHECKING:
    from sim.scene import SceneSpec

__all__ = ["validate_scene"]


def _label(i: int, o: ObjectSpec) -> str:
    return f"objects[{i}] (id {o.id}, {o.name!r})"


def validate_scene(scene: SceneSpec) -> None:
    """Raise :class:`SceneError` for the first inconsistency of ``scene``."""
    where = f"scene {scene.name!r}"
    if not isinstance(scene.name, str) or not scene.name.strip():
        raise SceneError("scene name must be a non-empty string")
    if isinstance(scene.seed, bool) or not isinstance(scene.seed, int) or scene.seed < 0:
        raise SceneError(f"{where}: seed must be an integer >= 0, got {scene.seed!r}")
    if isinstance(scene.start_ns, bool) or not isinstance(scene.start_ns, int) \
            or scene.start_ns < 0:
        raise SceneError(f"{where}: start_ns must be an integer >= 0 (ns since the epoch)")
    objs = scene.objects
    index: dict[int, int] = {}
    for i, o in enumerate(objs):
        if not isinstance(o, ObjectSpec):
            raise SceneError(f"{where}: objects[{i}] is not an ObjectSpec")
        if o.id in index:
            raise SceneError(f"{where}: {_label(i, o)}.id: duplicate id {o.id} "
                             f"(also objects[{index[o.id]}])")
        index[o.id] = i
    for i, o in enumerate(objs):
        if o.on is not None and o.on not in index:
            raise SceneError(f"{where}: {_label(i, o)}.on: there is no object with id {o.on}")
        if o.on is not None and objs[index[o.on]].shape is Shape.BOTTLE:
            raise SceneError(f"{where}: {_label(i, o)}.on: object {o.on} is a bottle; nothing "
                             "can stand on its neck")
    # Stacking cycles: follow 'on' links from every object.
    for i, o in enumerate(objs):
        seen = [o.id]
        cur = o
        while cur.on is not None:
            if cur.on in seen:
                cycle = " -> ".join(str(v) for v in [*seen[seen.index(cur.on):], cur.on])
                raise SceneError(f"{where}: {_label(i, o)}.on: stacking cycle {cycle}")
            seen.append(cur.on)
            cur = objs[index[cur.on]]
    _check_dialogue(scene, where)
    _check_world(scene, where)
    resolved = resolve_objects(objs, scene.table.height)
    _check_support(scene, resolved, index, where)
    _check_overlaps(resolved, where)


def _check_dialogue(scene: SceneSpec, where: str) -> None:
    prev = -1.0
    for i, line in enumerate(scene.dialogue):
        if line.time_s < prev:
            raise SceneError(f"{where}: dialogue[{i}].time_s {line.time_s} is earlier than "
                             f"the line before ({prev}); lines must be in time order")
        prev = line.time_s


def _check_world(scene: SceneSpec, where: str) -> None:
    t, r = scene.table, scene.room
    (tx0, tx1), (ty0, ty1) = t.x_range, t.y_range
    (rx0, rx1), (ry0, ry1) = r.x_range, r.y_range
    if not (rx0 < tx0 and tx1 < rx1 and ry0 < ty0 and ty1 < ry1):
        raise SceneError(f"{where}: table: the table top is not inside the room walls")
    if not (rx0 < 0 < rx1 and ry0 < 0 < ry1):
        raise SceneError(f"{where}: room: the robot (base_link origin) is outside the walls")
    if tx0 <= 0 <= tx1 and ty0 <= 0 <= ty1:
        raise SceneError(f"{where}: table: the table stands on the robot (base_link origin)")
    if t.height >= r.height:
        raise SceneError(f"{where}: table.height must be below room.height")


def _check_support(scene: SceneSpec, resolved: tuple[ResolvedObject, ...],
                   index: Mapping[int, int], where: str) -> None:
    t = scene.table
    (x0, x1), (y0, y1) = t.x_range, t.y_range
    for i, ro in enumerate(resolved):
        o = ro.spec
        if o.on is None:
            if o.shape is Shape.BOX:
                pts = footprint_corners(o)
                inside = bool(np.all((pts[:, 0] >= x0 - TOUCH_M) & (pts[:, 0] <= x1 + TOUCH_M)
                                     & (pts[:, 1] >= y0 - TOUCH_M) & (pts[:, 1] <= y1 + TOUCH_M)))
            else:
                rad = o.size[0] / 2
                px, py = o.position
                inside = (x0 - TOUCH_M <= px - rad and px + rad <= x1 + TOUCH_M
                          and y0 - TOUCH_M <= py - rad and py + rad <= y1 + TOUCH_M)
            if not inside:
                raise SceneError(
                    f"{where}: {_label(i, o)}.position: {list(o.position)} puts the object "
                    f"(partly) off the table top (x {x0:.3f}..{x1:.3f}, y {y0:.3f}..{y1:.3f})")
        else:
            sup = scene.objects[index[o.on]]
            if not point_in_footprint(o.position, sup):
                raise SceneError(
                    f"{where}: {_label(i, o)}.position: its centre {list(o.position)} is not "
                    f"over the top of object {sup.id} ({sup.name!r}) it stands on")


def _check_overlaps(resolved: tuple[ResolvedObject, ...], where: str) -> None:
    n = len(resolved)
    if n < 2:
        return
    xy = np.array([r.position[:2] for r in resolved])
    rad = np.array([r.spec.radius for r in resolved])
    z0 = np.array([r.bottom_z for r in resolved])
    z1 = np.array([r.top_z for r in resolved])
    order = np.argsort(xy[:, 0], kind="stable")
    max_r = float(rad.max())
    xs = xy[order, 0]
    for a_pos in range(n):
        i = int(order[a_pos])
        # Sweep along x: only objects within the sum of the largest radii can touch.
        hi = int(np.searchsorted(xs, xs[a_pos] + rad[i] + max_r, side="right"))
        cand = order[a_pos + 1:hi]
        if cand.size == 0:
            continue
        d = np.hypot(xy[cand, 0] - xy[i, 0], xy[cand, 1] - xy[i, 1])
        close = cand[(d < rad[cand] + rad[i] - TOUCH_M)
                     & (np.minimum(z1[cand], z1[i]) - np.maximum(z0[cand], z0[i]) > TOUCH_M)]
        for j in sorted(int(v) for v in close):
            a, b = resolved[min(i, j)].spec, resolved[max(i, j)].spec
            if footprints_overlap(a, b):
                raise SceneError(
                    f"{where}: {_label(min(i, j), a)} and {_label(max(i, j), b)} overlap "
                    f"(footprints intersect at the same height); move one of them")
