"""The simulated KeJia's world: the table, the room, the lighting and the objects.

Every record is immutable and validated on construction (a bad field raises
:class:`~sim.errors.SceneError` naming it). An :class:`ObjectSpec` gives an object's
placement (x, y on the table, what it stands on); :func:`resolve_objects` turns the
placements of a scene into full poses (:class:`ResolvedObject`), the one computation the
renderer, the ground-truth topic and the spatial-relation tests share.
:func:`footprints_overlap` is the exact footprint test (rotated rectangles for boxes,
discs for bottles and cans) of the scene's validation, the generator and the executor.

Frames and units: ``base_link`` (REP 103: x forward, y left, z up), metres, radians;
colours are 0-255 RGB.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from recorder.samples import GroundTruthObject
from sim.errors import SceneError
from sim.limits import (
    MAX_CATEGORIES,
    MAX_COLORS,
    MAX_NAME_CHARS,
    MAX_OBJECT_ID,
    MAX_ROOM_HEIGHT_M,
    MAX_ROOM_SIZE_M,
    MAX_TEXTURE_SEED,
    MAX_WALL_THICKNESS_M,
    MIN_OBJECT_SIZE_M,
    check_color,
    check_count,
    check_finite,
    check_int,
    check_number,
    check_positive,
    check_text,
)
from sim.objects import RGB, ObjectModel, Shape, find_model
from sim.poses import Pose, Quat, Vec2, Vec3

__all__ = [
    "TOUCH_M",
    "LightingSpec",
    "ObjectSpec",
    "ResolvedObject",
    "RoomSpec",
    "TableSpec",
    "footprint_corners",
    "footprints_overlap",
    "point_in_footprint",
    "resolve_objects",
]

TOUCH_M = 1e-6
"""Geometric slack (metres) below which touching is not overlapping: objects standing
exactly side by side or exactly on top of each other are valid."""


@dataclass(frozen=True, slots=True)
class TableSpec:
    """The table: an axis-aligned top (``size`` = extents along x and y, ``height`` = z of
    the top surface) centred at ``center`` (x, y), on four square legs."""

    center: Vec2 = (0.80, 0.0)
    size: Vec2 = (0.60, 1.00)
    height: float = 0.75
    thickness: float = 0.03
    leg_size: float = 0.05  # side of the square legs
    leg_inset: float = 0.04  # from the edge of the top to the leg's outer face
    color: RGB = (150, 110, 70)

    def __post_init__(self) -> None:
        check_finite(self.center, 2, "table.center")
        check_positive(self.size, 2, "table.size")
        for name in ("height", "thickness", "leg_size"):
            check_positive((getattr(self, name),), 1, f"table.{name}")
        for k, v in enumerate(self.size):
            check_number(v, f"table.size[{k}]", 0.0, MAX_ROOM_SIZE_M, "m")
        check_number(self.height, "table.height", 0.0, MAX_ROOM_HEIGHT_M, "m")
        if self.thickness >= self.height:
            raise SceneError("table.thickness must be smaller than table.height")
        if self.leg_inset < 0 or 2 * (self.leg_inset + self.leg_size) > min(self.size):
            raise SceneError("table.leg_inset/leg_size: the legs do not fit under the top")
        check_color(self.color, "table.color")

    @property
    def x_range(self) -> Vec2:
        return (self.center[0] - self.size[0] / 2, self.center[0] + self.size[0] / 2)

    @property
    def y_range(self) -> Vec2:
        return (self.center[1] - self.size[1] / 2, self.center[1] + self.size[1] / 2)

    def leg_centers(self) -> tuple[Vec2, ...]:
        """(x, y) of the four legs' axes: front-left, front-right, back-left, back-right."""
        off = self.leg_inset + self.leg_size / 2
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        return ((x0 + off, y1 - off), (x0 + off, y0 + off),
                (x1 - off, y1 - off), (x1 - off, y0 + off))


@dataclass(frozen=True, slots=True)
class RoomSpec:
    """Four walls forming an axis-aligned rectangle around the robot, and the floor (z=0)."""

    center: Vec2 = (1.0, 0.0)
    size: Vec2 = (5.0, 4.0)
    height: float = 2.6
    wall_thickness: float = 0.10
    wall_color: RGB = (205, 200, 190)
    floor_color: RGB = (120, 120, 125)

    def __post_init__(self) -> None:
        check_finite(self.center, 2, "room.center")
        check_positive(self.size, 2, "room.size")
        for name in ("height", "wall_thickness"):
            check_positive((getattr(self, name),), 1, f"room.{name}")
        for k, v in enumerate(self.size):
            check_number(v, f"room.size[{k}]", 0.0, MAX_ROOM_SIZE_M, "m")
        check_number(self.height, "room.height", 0.0, MAX_ROOM_HEIGHT_M, "m")
        check_number(self.wall_thickness, "room.wall_thickness", 0.0, MAX_WALL_THICKNESS_M, "m")
        check_color(self.wall_color, "room.wall_color")
        check_color(self.floor_color, "room.floor_color")

    @property
    def x_range(self) -> Vec2:
        return (self.center[0] - self.size[0] / 2, self.center[0] + self.size[0] / 2)

    @property
    def y_range(self) -> Vec2:
        return (self.center[1] - self.size[1] / 2, self.center[1] + self.size[1] / 2)


@dataclass(frozen=True, slots=True)
class LightingSpec:
    """One directional light plus ambient light (Lambertian shading factors in [0, 1]).

    ``direction`` points from the light into the scene (base_link), e.g. from above and
    behind the robot's right shoulder: ``(0.3, 0.2, -1.0)``."""

    direction: Vec3 = (0.3, 0.2, -1.0)
    ambient: float = 0.40
    intensity: float = 0.70

    def __post_init__(self) -> None:
        check_finite(self.direction, 3, "lighting.direction")
        if math.sqrt(sum(v * v for v in self.direction)) < 1e-9:
            raise SceneError("lighting.direction must not be the zero vector")
        for name in ("ambient", "intensity"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise SceneError(f"lighting.{name} must be in [0, 1], got {v}")

    def unit_direction(self) -> np.ndarray:
        d = np.asarray(self.direction, dtype=float)
        return d / np.linalg.norm(d)


@dataclass(frozen=True, slots=True)
class ObjectSpec:
    """An object on the table (or on another object).

    ``size`` is the extent along the object's own x, y, z (bottles and cans:
    ``(diameter, diameter, height)``); ``position`` is its centre's (x, y) in
    ``base_link``; ``yaw`` turns it about z (radians); ``on`` is the id of the object it
    stands on, ``None`` for the table top. The z coordinate is derived. ``colors``,
    ``texture_seed``, ``dark`` and ``specular`` drive the texture and the depth noise.
    """

    id: int
    name: str
    categories: tuple[str, ...]
    shape: Shape
    size: Vec3
    position: Vec2
    yaw: float = 0.0
    on: int | None = None
    colors: tuple[RGB, ...] = ((200, 200, 200),)
    texture_seed: int = 0
    dark: bool = False
    specular: bool = False

    def __post_init__(self) -> None:
        # the instance mask is uint16 and 0 means "no object"
        check_int(self.id, "id", 1, MAX_OBJECT_ID)
        check_text(self.name, "name", MAX_NAME_CHARS)
        if isinstance(self.categories, str) or not all(
                isinstance(c, str) and c for c in self.categories):
            raise SceneError(f"categories must be non-empty strings, got {self.categories!r}")
        check_count(len(self.categories), "categories", MAX_CATEGORIES)
        for k, category in enumerate(self.categories):
            check_text(category, f"categories[{k}]", MAX_NAME_CHARS)
        # Lists from code or files become tuples, so that equal specs compare equal.
        object.__setattr__(self, "categories", tuple(self.categories))
        for name, n in (("size", 3), ("position", 2)):
            check_finite(getattr(self, name), n, name)
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        check_finite((self.yaw,), 1, "yaw")
        object.__setattr__(self, "yaw", float(self.yaw))
        object.__setattr__(self, "colors", tuple(
            tuple(c) if isinstance(c, list | tuple) else c for c in self.colors))
        try:
            object.__setattr__(self, "shape", Shape(self.shape))
        except ValueError as err:
            raise SceneError(
                f"shape: unknown shape {self.shape!r} (expected one of "
                f"{', '.join(s.value for s in Shape)})") from err
        check_positive(self.size, 3, "size")
        for k, v in enumerate(self.size):
            check_number(v, f"size[{k}]", MIN_OBJECT_SIZE_M, MAX_ROOM_SIZE_M, "m")
        if self.shape is not Shape.BOX and abs(self.size[0] - self.size[1]) > 1e-9:
            raise SceneError(f"size: a {self.shape} needs size (diameter, diameter, height)")
        if self.on is not None and (isinstance(self.on, bool) or not isinstance(self.on, int)):
            raise SceneError(f"on must be an object id or null, got {self.on!r}")
        if self.on == self.id:
            raise SceneError("on: an object cannot stand on itself")
        if not self.colors:
            raise SceneError("colors: at least one base colour is needed")
        check_count(len(self.colors), "colors", MAX_COLORS)
        for c in self.colors:
            check_color(c, "colors")
        check_int(self.texture_seed, "texture_seed", 0, MAX_TEXTURE_SEED)

    @classmethod
    def from_model(cls, model: ObjectModel | str, id: int, position: Iterable[float],
                   **overrides: Any) -> ObjectSpec:
        """An object of the catalogue (by entry or name) placed at ``position``."""
        m = find_model(model) if isinstance(model, str) else model
        x, y = (float(v) for v in position)
        fields: dict[str, Any] = dict(
            id=id, name=m.name, categories=m.categories, shape=m.shape, size=m.size,
            position=(x, y), colors=m.colors, dark=m.dark, specular=m.specular)
        fields.update(overrides)
        return cls(**fields)

    @property
    def radius(self) -> float:
        """Radius of the smallest vertical cylinder around the object's axis that holds it."""
        if self.shape is Shape.BOX:
            return math.hypot(self.size[0], self.size[1]) / 2
        return self.size[0] / 2

    def footprint_extent(self) -> Vec2:
        """Extents along base_link x and y of the footprint (after ``yaw``)."""
        if self.shape is not Shape.BOX:
            return (self.size[0], self.size[1])
        c, s = abs(math.cos(self.yaw)), abs(math.sin(self.yaw))
        return (c * self.size[0] + s * self.size[1], s * self.size[0] + c * self.size[1])


@dataclass(frozen=True, slots=True)
class ResolvedObject:
    """An object with its full pose: ``position`` is the centre of its box in base_link."""

    spec: ObjectSpec
    position: Vec3
    rotation: Quat

    @property
    def id(self) -> int:
        return self.spec.id

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def size(self) -> Vec3:
        return self.spec.size

    @property
    def pose(self) -> Pose:
        return Pose(self.position, self.rotation)

    def matrix(self) -> np.ndarray:
        """4x4 pose of the object's box centre (object frame -> base_link)."""
        return self.pose.matrix()

    @property
    def bottom_z(self) -> float:
        return self.position[2] - self.spec.size[2] / 2

    @property
    def top_z(self) -> float:
        return self.position[2] + self.spec.size[2] / 2

    def aabb(self) -> tuple[Vec3, Vec3]:
        """The axis-aligned box in base_link that holds the object: ``(min, max)``."""
        ex, ey = self.spec.footprint_extent()
        x, y, z = self.position
        h = self.spec.size[2]
        return ((x - ex / 2, y - ey / 2, z - h / 2), (x + ex / 2, y + ey / 2, z + h / 2))

    def aabb_size(self) -> Vec3:
        ex, ey = self.spec.footprint_extent()
        return (ex, ey, self.spec.size[2])

    def to_ground_truth(self) -> GroundTruthObject:
        s = self.spec
        return GroundTruthObject(s.id, s.name, s.categories, s.shape.value, self.position,
                                 self.rotation, s.size, s.on)


def resolve_objects(objects: tuple[ObjectSpec, ...], table_height: float
                    ) -> tuple[ResolvedObject, ...]:
    """Every object's full pose, in the order of ``objects`` (see
    :meth:`sim.scene.SceneSpec.resolved_objects`)."""
    by_id = {o.id: o for o in objects}
    base: dict[int, float] = {}

    def bottom(o: ObjectSpec) -> float:
        chain: list[ObjectSpec] = []
        cur: ObjectSpec | None = o
        while cur is not None and cur.id not in base:
            chain.append(cur)
            cur = None if cur.on is None else by_id[cur.on]
        z = table_height if cur is None else base[cur.id] + cur.size[2]
        for c in reversed(chain):
            base[c.id] = z
            z += c.size[2]
        return base[o.id]

    out = []
    for o in objects:
        z0 = bottom(o)
        half = o.yaw / 2
        out.append(ResolvedObject(o, (o.position[0], o.position[1], z0 + o.size[2] / 2),
                                  (0.0, 0.0, math.sin(half), math.cos(half))))
    return tuple(out)


def footprint_corners(o: ObjectSpec) -> np.ndarray:
    """The ``(4, 2)`` x, y corners of the rectangle around ``o`` after its yaw."""
    hx, hy = o.size[0] / 2, o.size[1] / 2
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(o.position)


def point_in_footprint(p: Vec2, o: ObjectSpec, margin: float = 0.0) -> bool:
    """Is the point ``p`` (x, y) over the footprint of ``o``, widened by ``margin``?"""
    dx, dy = p[0] - o.position[0], p[1] - o.position[1]
    if o.shape is not Shape.BOX:
        return math.hypot(dx, dy) <= o.size[0] / 2 + margin
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return abs(lx) <= o.size[0] / 2 + margin and abs(ly) <= o.size[1] / 2 + margin


def footprints_overlap(a: ObjectSpec, b: ObjectSpec) -> bool:
    """Do the footprints of ``a`` and ``b`` (boxes after yaw, discs for bottles and cans)
    overlap by more than a micrometre? Objects that merely touch do not."""
    round_a, round_b = a.shape is not Shape.BOX, b.shape is not Shape.BOX
    if round_a and round_b:
        d = math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1])
        return d < a.size[0] / 2 + b.size[0] / 2 - TOUCH_M
    if round_a or round_b:
        circ, box = (a, b) if round_a else (b, a)
        dx, dy = circ.position[0] - box.position[0], circ.position[1] - box.position[1]
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        hx, hy = box.size[0] / 2, box.size[1] / 2
        if abs(lx) <= hx and abs(ly) <= hy:
            return True
        qx, qy = max(-hx, min(hx, lx)), max(-hy, min(hy, ly))
        return math.hypot(lx - qx, ly - qy) < circ.size[0] / 2 - TOUCH_M
    pa, pb = footprint_corners(a), footprint_corners(b)
    for poly in (pa, pb):
        for k in range(2):
            edge = poly[k + 1] - poly[k]
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            ra, rb = pa @ axis, pb @ axis
            if min(ra.max(), rb.max()) - max(ra.min(), rb.min()) <= TOUCH_M:
                return False
    return True
