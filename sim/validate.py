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
from sim.limits import (
    MAX_DIALOGUE_LINES,
    MAX_NAME_CHARS,
    MAX_OBJECTS,
    MAX_RENDER_BYTES,
    MAX_SEED,
    MAX_START_NS,
    MAX_TEXT_CHARS,
    check_count,
    check_int,
    check_text,
)
from sim.objects import Shape
from sim.textures import texture_size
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

__all__ = [
    "CAMERA_BYTES_PER_PIXEL",
    "KINECT_BYTES_PER_PIXEL",
    "LASER_BYTES_PER_BEAM",
    "RENDER_BASE_BYTES",
    "SUPERSAMPLE_BYTES_PER_RAY",
    "TEXTURE_BYTES_PER_TEXEL",
    "check_render_memory",
    "render_memory_bytes",
    "validate_scene",
]


def _label(i: int, o: ObjectSpec) -> str:
    return f"objects[{i}] (id {o.id}, {o.name!r})"


def validate_scene(scene: SceneSpec) -> None:
    """Raise :class:`SceneError` for the first inconsistency of ``scene``."""
    if not isinstance(scene.name, str) or not scene.name.strip():
        raise SceneError("scene name must be a non-empty string")
    check_text(scene.name, "name", MAX_NAME_CHARS)
    where = f"scene {scene.name!r}"
    try:
        check_int(scene.seed, "seed", 0, MAX_SEED)
        check_int(scene.start_ns, "start_ns (ns since the epoch)", 0, MAX_START_NS)
        check_text(scene.description, "description", MAX_TEXT_CHARS, empty=True)
        check_count(len(scene.objects), "objects", MAX_OBJECTS)
        check_count(len(scene.dialogue), "dialogue", MAX_DIALOGUE_LINES)
    except SceneError as err:
        raise SceneError(f"{where}: {err}") from err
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
    _check_extents(scene, resolved, where)
    _check_support(scene, resolved, index, where)
    _check_overlaps(resolved, where)
    check_render_memory(scene)


def _check_extents(scene: SceneSpec, resolved: tuple[ResolvedObject, ...], where: str) -> None:
    """Every object fits on the table top (footprint after yaw) and under the ceiling."""
    t, ceiling = scene.table, scene.room.height
    for i, ro in enumerate(resolved):
        o = ro.spec
        ex, ey = o.footprint_extent()
        if ex > t.size[0] + TOUCH_M or ey > t.size[1] + TOUCH_M:
            raise SceneError(
                f"{where}: {_label(i, o)}.size: {list(o.size)} gives a footprint of "
                f"{ex:.3f} x {ey:.3f} m, larger than the table top ({t.size[0]:g} x "
                f"{t.size[1]:g} m)")
        if ro.top_z > ceiling + TOUCH_M:
            raise SceneError(
                f"{where}: {_label(i, o)}.size: its top at z = {ro.top_z:.3f} m (height "
                f"{o.size[2]:g} m) is above the ceiling (room.height {ceiling:g} m)")


# Memory per unit of a session's renders (bytes), measured as the peak resident memory of
# whole sessions (tests/sim/test_limits.py checks that the estimate bounds it). The Kinect
# keeps its noise-free render (colour, depth, normals, reflectances, hit points) and the
# static parts of its depth and colour noise; the 1394 camera its colour noise base; a
# supersampled image casts ss * ss rays per pixel; a label texture is kept as uint8 and as
# the float32 mip pyramid of the texture atlas.
RENDER_BASE_BYTES = 320 * 2**20
"""The interpreter, numpy, OpenCV, open3d and the room's textures."""
KINECT_BYTES_PER_PIXEL = 240
CAMERA_BYTES_PER_PIXEL = 140
SUPERSAMPLE_BYTES_PER_RAY = 40
TEXTURE_BYTES_PER_TEXEL = 72
LASER_BYTES_PER_BEAM = 256


def render_memory_bytes(scene: SceneSpec, kinect_supersample: int = 1,
                        camera1394_supersample: int = 1) -> int:
    """An upper estimate of the memory (bytes) a simulated session of ``scene`` takes:
    its renders, noise bases, one frame of each sensor and the objects' label textures."""
    rig = scene.sensors
    total = RENDER_BASE_BYTES
    for cam, per_pixel, ss in ((rig.kinect, KINECT_BYTES_PER_PIXEL, kinect_supersample),
                               (rig.camera_1394, CAMERA_BYTES_PER_PIXEL,
                                camera1394_supersample)):
        pixels = cam.width * cam.height
        total += pixels * per_pixel
        if ss > 1:
            total += pixels * ss * ss * SUPERSAMPLE_BYTES_PER_RAY
    total += rig.laser.beams * LASER_BYTES_PER_BEAM
    for o in scene.objects:
        w, h = texture_size(o.shape, o.size)
        total += w * h * TEXTURE_BYTES_PER_TEXEL
    return total


def check_render_memory(scene: SceneSpec, kinect_supersample: int = 1,
                        camera1394_supersample: int = 1) -> int:
    """:func:`render_memory_bytes`, or :class:`SceneError` above :data:`MAX_RENDER_BYTES`."""
    need = render_memory_bytes(scene, kinect_supersample, camera1394_supersample)
    if need > MAX_RENDER_BYTES:
        rig, n = scene.sensors, len(scene.objects)
        raise SceneError(
            f"scene {scene.name!r}: rendering would take about {need / 2**30:.1f} GiB, above "
            f"the limit of {MAX_RENDER_BYTES / 2**30:g} GiB (Kinect {rig.kinect.width} x "
            f"{rig.kinect.height}, 1394 camera {rig.camera_1394.width} x "
            f"{rig.camera_1394.height} px, supersampling {kinect_supersample} and "
            f"{camera1394_supersample}, {n} object texture{'' if n == 1 else 's'}); use "
            "smaller images or objects")
    return need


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
        # a necessary condition only, loose by TOUCH_M: numpy's hypot and footprints_overlap's
        # (math.hypot) may differ in the last bit, so the prefilter must not decide the limit
        close = cand[(d < rad[cand] + rad[i])
                     & (np.minimum(z1[cand], z1[i]) - np.maximum(z0[cand], z0[i]) > TOUCH_M)]
        for j in sorted(int(v) for v in close):
            a, b = resolved[min(i, j)].spec, resolved[max(i, j)].spec
            if footprints_overlap(a, b):
                raise SceneError(
                    f"{where}: {_label(min(i, j), a)} and {_label(max(i, j), b)} overlap "
                    f"(footprints intersect at the same height); move one of them")
