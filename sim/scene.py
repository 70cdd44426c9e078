"""The simulated KeJia's world as a typed value: table, room, objects, sensors, dialogue.

A :class:`SceneSpec` is everything the simulator needs to produce a recording: the table
and the room the laser sees, the objects on the table (:class:`ObjectSpec`, possibly
stacked), the sensor rig (Kinect, 1394 camera, laser: poses in ``base_link`` and
intrinsics), the lighting, the sensor noise parameters (:class:`NoiseSpec`) and a timed
dialogue script. It is immutable and validated on construction, so a scene that exists
is physically consistent (no overlapping objects, nothing off the table, no stacking
cycles); a bad scene raises :class:`SceneError` naming the offending field.

:meth:`SceneSpec.resolved_objects` turns the placement (x, y on the table, what an object
stands on) into full poses; the renderer, the ground-truth topic and the spatial-relation
tests all use this one computation.

Frames and units: ``base_link`` (REP 103: x forward, y left, z up), metres, radians;
camera poses are the poses of their *optical* frames (z along the viewing direction,
x right, y down); colours are 0-255 RGB. The file form (YAML or JSON) is documented in
``docs/scene-spec.md``; :func:`load_scene` and :func:`dump_scene` read and write it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from recorder.samples import GroundTruthObject
from sim.errors import SceneError
from sim.objects import CATALOGUE, RGB, ObjectModel, Shape, find_model

__all__ = [
    "DEFAULT_START_NS",
    "SCENES_DIR",
    "SCENE_FORMAT",
    "CameraSpec",
    "DialogueLine",
    "LaserSpec",
    "LightingSpec",
    "NoiseSpec",
    "ObjectSpec",
    "Pose",
    "ResolvedObject",
    "RoomSpec",
    "SceneError",
    "SceneSpec",
    "SensorRig",
    "Shape",
    "Speaker",
    "TableSpec",
    "beam_geometry",
    "builtin_scene_names",
    "dump_scene",
    "footprints_overlap",
    "load_scene",
    "scene_from_dict",
    "scene_to_dict",
]

SCENE_FORMAT = "kejia.scene/1"
DEFAULT_START_NS = 1_767_225_600_000_000_000  # 2026-01-01T00:00:00Z, a fixed capture epoch
SCENES_DIR = Path(__file__).resolve().parent / "scenes"

# Geometric slack (metres) below which touching is not overlapping: objects standing
# exactly side by side or exactly on top of each other are valid.
_TOUCH = 1e-6

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # x, y, z, w (the order of recorder.samples)



class Speaker(StrEnum):
    USER = "user"
    ROBOT = "robot"


# ------------------------------------------------------------------------------ helpers
def _finite(values: Iterable[Any], n: int, what: str) -> None:
    vals = tuple(values)
    if len(vals) != n or any(isinstance(v, bool) or not isinstance(v, int | float)
                             or not math.isfinite(v) for v in vals):
        shown = vals[0] if n == 1 and len(vals) == 1 else vals
        raise SceneError(f"{what} must be {n} finite number(s), got {shown!r}")


def _positive(values: Iterable[Any], n: int, what: str) -> None:
    vals = tuple(values)
    _finite(vals, n, what)
    if any(v <= 0 for v in vals):
        raise SceneError(f"{what} must be > 0, got {vals[0] if n == 1 else vals!r}")


def _color(c: Any, what: str) -> None:
    _parse_color(c, what)


# ---------------------------------------------------------------------------------- poses
def _quat_from_matrix(r: np.ndarray) -> Quat:
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (
            m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (
            m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (
            m[1, 2] + m[2, 1]) / s
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (
            m[1, 2] + m[2, 1]) / s, 0.25 * s
    if w < 0:  # one canonical sign, so equal rotations compare equal
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (float(x / n), float(y / n), float(z / n), float(w / n))


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


# Rotation from a sensor body frame (x forward, y left, z up) to its optical frame
# (z forward, x right, y down): the columns are the optical axes in body coordinates.
_BODY_TO_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True, slots=True)
class Pose:
    """A rigid transform: ``position`` in metres and ``rotation`` as a unit quaternion
    ``(x, y, z, w)``, the pose of a child frame in its parent (here ``base_link``)."""

    position: Vec3 = (0.0, 0.0, 0.0)
    rotation: Quat = (0.0, 0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        _finite(self.position, 3, "position")
        _finite(self.rotation, 4, "rotation")
        n = math.sqrt(sum(v * v for v in self.rotation))
        if abs(n - 1.0) > 1e-6:
            raise SceneError(f"rotation must be a unit quaternion (x, y, z, w), norm is {n:.6g}")

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> Pose:
        m = np.asarray(matrix, dtype=float)
        t = m[:3, 3]
        return cls((float(t[0]), float(t[1]), float(t[2])), _quat_from_matrix(m[:3, :3]))

    @classmethod
    def from_rpy(cls, position: Iterable[float], rpy: Iterable[float],
                 optical: bool = False) -> Pose:
        """Roll, pitch, yaw (radians, fixed axes x-y-z) of a body frame (x forward, z up).

        With ``optical`` the pose is that of the body's optical frame (z forward, x right,
        y down), the frame a camera image is expressed in.
        """
        r = _rpy_matrix(*(float(v) for v in rpy))
        if optical:
            r = r @ _BODY_TO_OPTICAL
        m = np.eye(4)
        m[:3, :3] = r
        m[:3, 3] = [float(v) for v in position]
        return cls.from_matrix(m)

    @classmethod
    def look_at(cls, eye: Iterable[float], target: Iterable[float],
                up: Iterable[float] = (0.0, 0.0, 1.0)) -> Pose:
        """The optical-frame pose of a camera at ``eye`` looking at ``target``, image
        "up" towards ``up`` (no roll)."""
        e, t, u = (np.asarray([float(v) for v in a]) for a in (eye, target, up))
        z = t - e
        if np.linalg.norm(z) < 1e-9:
            raise SceneError("look_at target coincides with the camera position")
        z = z / np.linalg.norm(z)
        x = np.cross(z, u)
        if np.linalg.norm(x) < 1e-9:
            raise SceneError("look_at: the viewing direction is parallel to 'up'")
        x = x / np.linalg.norm(x)
        y = np.cross(z, x)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, e
        return cls.from_matrix(m)

    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix mapping child coordinates to parent coordinates."""
        x, y, z, w = self.rotation
        m = np.eye(4)
        m[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
        m[:3, 3] = self.position
        return m


# ------------------------------------------------------------------------------ the world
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
        _finite(self.center, 2, "table.center")
        _positive(self.size, 2, "table.size")
        for name in ("height", "thickness", "leg_size"):
            _positive((getattr(self, name),), 1, f"table.{name}")
        if self.thickness >= self.height:
            raise SceneError("table.thickness must be smaller than table.height")
        if self.leg_inset < 0 or 2 * (self.leg_inset + self.leg_size) > min(self.size):
            raise SceneError("table.leg_inset/leg_size: the legs do not fit under the top")
        _color(self.color, "table.color")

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
        _finite(self.center, 2, "room.center")
        _positive(self.size, 2, "room.size")
        for name in ("height", "wall_thickness"):
            _positive((getattr(self, name),), 1, f"room.{name}")
        _color(self.wall_color, "room.wall_color")
        _color(self.floor_color, "room.floor_color")

    @property
    def x_range(self) -> Vec2:
        return (self.center[0] - self.size[0] / 2, self.center[0] + self.size[0] / 2)

    @property
    def y_range(self) -> Vec2:
        return (self.center[1] - self.size[1] / 2, self.center[1] + self.size[1] / 2)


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
        if isinstance(self.id, bool) or not isinstance(self.id, int) or self.id <= 0:
            raise SceneError(f"id must be a positive integer, got {self.id!r}")
        if not isinstance(self.name, str) or not self.name.strip():
            raise SceneError("name must be a non-empty string")
        if isinstance(self.categories, str) or not all(
                isinstance(c, str) and c for c in self.categories):
            raise SceneError(f"categories must be non-empty strings, got {self.categories!r}")
        # Lists from code or files become tuples, so that equal specs compare equal.
        object.__setattr__(self, "categories", tuple(self.categories))
        for name, n in (("size", 3), ("position", 2)):
            _finite(getattr(self, name), n, name)
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        _finite((self.yaw,), 1, "yaw")
        object.__setattr__(self, "yaw", float(self.yaw))
        object.__setattr__(self, "colors", tuple(
            tuple(c) if isinstance(c, list | tuple) else c for c in self.colors))
        try:
            object.__setattr__(self, "shape", Shape(self.shape))
        except ValueError as err:
            raise SceneError(
                f"shape: unknown shape {self.shape!r} (expected one of "
                f"{', '.join(s.value for s in Shape)})") from err
        _positive(self.size, 3, "size")
        if self.shape is not Shape.BOX and abs(self.size[0] - self.size[1]) > 1e-9:
            raise SceneError(f"size: a {self.shape} needs size (diameter, diameter, height)")
        if self.on is not None and (isinstance(self.on, bool) or not isinstance(self.on, int)):
            raise SceneError(f"on must be an object id or null, got {self.on!r}")
        if self.on == self.id:
            raise SceneError("on: an object cannot stand on itself")
        if not self.colors:
            raise SceneError("colors: at least one base colour is needed")
        for c in self.colors:
            _color(c, "colors")
        if isinstance(self.texture_seed, bool) or not isinstance(self.texture_seed, int):
            raise SceneError(f"texture_seed must be an integer, got {self.texture_seed!r}")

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


# ---------------------------------------------------------------------------------- sensors
@dataclass(frozen=True, slots=True)
class CameraSpec:
    """A pinhole camera: image size, intrinsics (pixels), plumb-bob distortion, the pose of
    its optical frame in base_link and its frame rate. ``depth_range`` (metres) is set for
    a depth camera (readings outside it are missing)."""

    frame_id: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    pose: Pose
    rate_hz: float
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    depth_range: Vec2 | None = None

    def __post_init__(self) -> None:
        if not self.frame_id:
            raise SceneError("frame_id must not be empty")
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
                raise SceneError(f"{name} must be a positive integer, got {v!r}")
        for name in ("fx", "fy", "rate_hz"):
            _positive((getattr(self, name),), 1, name)
        for name in ("cx", "cy"):
            _finite((getattr(self, name),), 1, name)
        if len(self.distortion) != 5:
            raise SceneError("distortion must hold the five plumb-bob coefficients")
        _finite(self.distortion, 5, "distortion")
        if self.depth_range is not None:
            _positive(self.depth_range, 2, "depth_range")
            if self.depth_range[0] >= self.depth_range[1]:
                raise SceneError("depth_range must be (near, far) with near < far")

    @property
    def k(self) -> tuple[float, ...]:
        """The row-major 3x3 camera matrix."""
        return (self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)

    def k_matrix(self) -> np.ndarray:
        return np.array(self.k).reshape(3, 3)


def beam_geometry(fov_deg: float, beams: int) -> tuple[float, float]:
    """``(angle_min, angle_increment)`` of ``beams`` evenly spaced over ``fov_deg``,
    centred on the x axis (radians)."""
    return -math.radians(fov_deg) / 2, math.radians(fov_deg) / (beams - 1)


@dataclass(frozen=True, slots=True)
class LaserSpec:
    """A planar laser scanner in the x-y plane of its frame, beams spread evenly over
    ``fov_deg`` centred on the frame's x axis (default: a Hokuyo UTM-30LX)."""

    frame_id: str = "laser"
    pose: Pose = field(default_factory=lambda: Pose((0.20, 0.0, 0.30)))
    fov_deg: float = 270.0
    beams: int = 1081
    rate_hz: float = 40.0
    range_min: float = 0.10
    range_max: float = 30.0

    def __post_init__(self) -> None:
        if not self.frame_id:
            raise SceneError("laser.frame_id must not be empty")
        if not 0 < self.fov_deg <= 360:
            raise SceneError(f"laser.fov_deg must be in (0, 360], got {self.fov_deg}")
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 2:
            raise SceneError(f"laser.beams must be an integer >= 2, got {self.beams!r}")
        for name in ("rate_hz", "range_min", "range_max"):
            _positive((getattr(self, name),), 1, f"laser.{name}")
        if self.range_min >= self.range_max:
            raise SceneError("laser.range_min must be smaller than laser.range_max")

    @property
    def angle_min(self) -> float:
        return beam_geometry(self.fov_deg, self.beams)[0]

    @property
    def angle_increment(self) -> float:
        return beam_geometry(self.fov_deg, self.beams)[1]


def _default_kinect() -> CameraSpec:
    # KeJia's Kinect on its head, looking down at the table (Kinect v1 colour intrinsics).
    return CameraSpec("kinect_rgb", 640, 480, 525.0, 525.0, 319.5, 239.5,
                      Pose.look_at((0.05, 0.0, 1.35), (0.80, 0.0, 0.75)), 30.0,
                      depth_range=(0.5, 4.5))


def _default_camera_1394() -> CameraSpec:
    # The PointGrey 1394 camera beside the Kinect: 1280x960, about 60 degrees wide.
    return CameraSpec("camera1394", 1280, 960, 1100.0, 1100.0, 639.5, 479.5,
                      Pose.look_at((0.08, -0.06, 1.30), (0.80, 0.0, 0.78)), 15.0)


@dataclass(frozen=True, slots=True)
class SensorRig:
    """KeJia's sensors; ``tf_rate_hz`` is how often base_link -> sensor transforms are
    published. Ground truth is produced with every Kinect frame."""

    kinect: CameraSpec = field(default_factory=_default_kinect)
    camera_1394: CameraSpec = field(default_factory=_default_camera_1394)
    laser: LaserSpec = field(default_factory=LaserSpec)
    tf_rate_hz: float = 10.0

    def __post_init__(self) -> None:
        if self.kinect.depth_range is None:
            raise SceneError("sensors.kinect.depth_range is required (the Kinect is RGB-D)")
        _positive((self.tf_rate_hz,), 1, "sensors.tf_rate_hz")
        frames = [self.kinect.frame_id, self.camera_1394.frame_id, self.laser.frame_id]
        if len(set(frames)) != 3 or "base_link" in frames:
            raise SceneError(f"sensor frame ids must be distinct and not base_link: {frames}")


@dataclass(frozen=True, slots=True)
class LightingSpec:
    """One directional light plus ambient light (Lambertian shading factors in [0, 1]).

    ``direction`` points from the light into the scene (base_link), e.g. from above and
    behind the robot's right shoulder: ``(0.3, 0.2, -1.0)``."""

    direction: Vec3 = (0.3, 0.2, -1.0)
    ambient: float = 0.40
    intensity: float = 0.70

    def __post_init__(self) -> None:
        _finite(self.direction, 3, "lighting.direction")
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
class NoiseSpec:
    """Sensor noise, modelled on a Kinect v1, a PointGrey camera and a Hokuyo UTM-30LX.

    Depth (metres, z = depth of the pixel):

    - ``depth_sigma_coeff``: axial noise ``sigma_z = coeff * z**2`` (Khoshelham and
      Elberink 2012: 1.425e-3, i.e. 1.4 mm at 1 m, 5.7 mm at 2 m);
    - ``depth_step_coeff``: the disparity quantisation step ``coeff * z**2`` (1/8 pixel
      of disparity: 2.85e-3, 2.9 mm at 1 m); 0 disables it;
    - ``depth_quantum_m``: the output quantum (the uint16 image holds millimetres);
    - ``edge_threshold_m`` / ``edge_width_px`` / ``edge_dropout``: pixels within
      ``edge_width_px`` of a depth jump larger than ``edge_threshold_m`` are missing with
      probability ``edge_dropout`` (the Kinect's shadowed, jagged object borders);
    - ``dark_dropout`` / ``specular_dropout``: probability that a pixel on a dark or a
      specular surface is missing; ``grazing_angle_deg`` / ``grazing_dropout``: the same
      for surfaces seen at more than that incidence angle; ``random_dropout``: anywhere.

    Images: ``rgb_sigma`` and ``camera_1394_sigma`` are the standard deviations of
    per-channel Gaussian noise in 8-bit levels. Laser: ``laser_sigma_m`` range noise
    (UTM-30LX: +-30 mm at 3 sigma), ``laser_dropout`` missing returns.
    ``enabled: false`` renders every sensor noise-free (ground-truth tests).
    """

    enabled: bool = True
    depth_sigma_coeff: float = 1.425e-3
    depth_step_coeff: float = 2.85e-3
    depth_quantum_m: float = 0.001
    edge_threshold_m: float = 0.03
    edge_width_px: int = 2
    edge_dropout: float = 0.5
    dark_dropout: float = 0.6
    specular_dropout: float = 0.4
    grazing_angle_deg: float = 78.0
    grazing_dropout: float = 0.7
    random_dropout: float = 0.002
    rgb_sigma: float = 2.0
    camera_1394_sigma: float = 1.0
    laser_sigma_m: float = 0.01
    laser_dropout: float = 0.001

    def __post_init__(self) -> None:
        for name in ("depth_sigma_coeff", "depth_step_coeff", "depth_quantum_m",
                     "edge_threshold_m", "rgb_sigma", "camera_1394_sigma", "laser_sigma_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise SceneError(f"noise.{name} must be a finite number >= 0, got {v!r}")
        for name in ("edge_dropout", "dark_dropout", "specular_dropout", "grazing_dropout",
                     "random_dropout", "laser_dropout"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise SceneError(f"noise.{name} is a probability in [0, 1], got {v!r}")
        if not 0.0 < self.grazing_angle_deg <= 90.0:
            raise SceneError("noise.grazing_angle_deg must be in (0, 90]")
        if isinstance(self.edge_width_px, bool) or not isinstance(self.edge_width_px, int) \
                or self.edge_width_px < 0:
            raise SceneError("noise.edge_width_px must be an integer >= 0")

    def depth_sigma(self, z: np.ndarray | float) -> np.ndarray | float:
        """Axial standard deviation (metres) at depth ``z`` (metres)."""
        return self.depth_sigma_coeff * np.square(z) if self.enabled else 0.0 * np.square(z)


@dataclass(frozen=True, slots=True)
class DialogueLine:
    """One scripted utterance ``time_s`` seconds after the scene's ``start_ns``;
    ``confidence`` is the ASR confidence (1.0 for the robot's own lines)."""

    time_s: float
    speaker: Speaker
    text: str
    confidence: float = 1.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_s) and self.time_s >= 0):
            raise SceneError(f"time_s must be >= 0 seconds, got {self.time_s!r}")
        try:
            object.__setattr__(self, "speaker", Speaker(self.speaker))
        except ValueError as err:
            raise SceneError(
                f"speaker must be 'user' or 'robot', got {self.speaker!r}") from err
        if not isinstance(self.text, str) or not self.text.strip():
            raise SceneError("text must be a non-empty string")
        if not 0.0 <= self.confidence <= 1.0:
            raise SceneError(f"confidence must be in [0, 1], got {self.confidence!r}")

    def capture_ns(self, start_ns: int) -> int:
        return start_ns + round(self.time_s * 1e9)


# ---------------------------------------------------------------------------------- the scene
@dataclass(frozen=True, slots=True)
class SceneSpec:
    """A complete simulated scene; validated on construction (see the module docstring).

    ``seed`` drives every random choice of the simulator (noise); ``start_ns`` is the
    capture time of the first frame (nanoseconds since the Unix epoch, fixed so that the
    same spec gives the same recording).
    """

    name: str
    objects: tuple[ObjectSpec, ...]
    seed: int = 0
    start_ns: int = DEFAULT_START_NS
    table: TableSpec = field(default_factory=TableSpec)
    room: RoomSpec = field(default_factory=RoomSpec)
    sensors: SensorRig = field(default_factory=SensorRig)
    lighting: LightingSpec = field(default_factory=LightingSpec)
    noise: NoiseSpec = field(default_factory=NoiseSpec)
    dialogue: tuple[DialogueLine, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "dialogue", tuple(self.dialogue))
        _validate_scene(self)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(o.id for o in self.objects)

    def object(self, object_id: int) -> ObjectSpec:
        for o in self.objects:
            if o.id == object_id:
                return o
        raise SceneError(f"scene {self.name!r} has no object with id {object_id}")

    def with_objects(self, objects: Iterable[ObjectSpec]) -> SceneSpec:
        """The same scene with other objects (validated), e.g. after a robot moved one."""
        return replace(self, objects=tuple(objects))

    def with_object(self, obj: ObjectSpec) -> SceneSpec:
        """The scene with ``obj`` replacing the object of the same id (or added last)."""
        if obj.id not in self.ids:
            return self.with_objects((*self.objects, obj))
        return self.with_objects(obj if o.id == obj.id else o for o in self.objects)

    def without_objects(self, ids: Iterable[int]) -> SceneSpec:
        """The scene without the objects ``ids`` (e.g. one in the robot's gripper)."""
        drop = set(ids)
        missing = drop - set(self.ids)
        if missing:
            raise SceneError(f"scene {self.name!r} has no object with id {min(missing)}")
        return self.with_objects(o for o in self.objects if o.id not in drop)

    def resolved_objects(self) -> tuple[ResolvedObject, ...]:
        """Every object's full pose, in the order of :attr:`objects`.

        The z of an object's centre is the table height (or the top of the object it
        stands on) plus half its height; its rotation is its yaw about z.
        """
        return _resolve(self.objects, self.table.height)

    def transforms(self) -> tuple[tuple[str, Pose], ...]:
        """``(child_frame_id, pose in base_link)`` of each sensor."""
        s = self.sensors
        return ((s.kinect.frame_id, s.kinect.pose), (s.camera_1394.frame_id, s.camera_1394.pose),
                (s.laser.frame_id, s.laser.pose))


def _resolve(objects: tuple[ObjectSpec, ...], table_height: float) -> tuple[ResolvedObject, ...]:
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


# ------------------------------------------------------------------------------ validation
def _label(i: int, o: ObjectSpec) -> str:
    return f"objects[{i}] (id {o.id}, {o.name!r})"


def _validate_scene(scene: SceneSpec) -> None:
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
    resolved = _resolve(objs, scene.table.height)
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


def _corners(o: ObjectSpec) -> np.ndarray:
    hx, hy = o.size[0] / 2, o.size[1] / 2
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(o.position)


def _point_in_footprint(p: Vec2, o: ObjectSpec, margin: float = 0.0) -> bool:
    dx, dy = p[0] - o.position[0], p[1] - o.position[1]
    if o.shape is not Shape.BOX:
        return math.hypot(dx, dy) <= o.size[0] / 2 + margin
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return abs(lx) <= o.size[0] / 2 + margin and abs(ly) <= o.size[1] / 2 + margin


def _check_support(scene: SceneSpec, resolved: tuple[ResolvedObject, ...],
                   index: Mapping[int, int], where: str) -> None:
    t = scene.table
    (x0, x1), (y0, y1) = t.x_range, t.y_range
    for i, ro in enumerate(resolved):
        o = ro.spec
        if o.on is None:
            if o.shape is Shape.BOX:
                pts = _corners(o)
                inside = bool(np.all((pts[:, 0] >= x0 - _TOUCH) & (pts[:, 0] <= x1 + _TOUCH)
                                     & (pts[:, 1] >= y0 - _TOUCH) & (pts[:, 1] <= y1 + _TOUCH)))
            else:
                rad = o.size[0] / 2
                px, py = o.position
                inside = (x0 - _TOUCH <= px - rad and px + rad <= x1 + _TOUCH
                          and y0 - _TOUCH <= py - rad and py + rad <= y1 + _TOUCH)
            if not inside:
                raise SceneError(
                    f"{where}: {_label(i, o)}.position: {list(o.position)} puts the object "
                    f"(partly) off the table top (x {x0:.3f}..{x1:.3f}, y {y0:.3f}..{y1:.3f})")
        else:
            sup = scene.objects[index[o.on]]
            if not _point_in_footprint(o.position, sup):
                raise SceneError(
                    f"{where}: {_label(i, o)}.position: its centre {list(o.position)} is not "
                    f"over the top of object {sup.id} ({sup.name!r}) it stands on")


def footprints_overlap(a: ObjectSpec, b: ObjectSpec) -> bool:
    """Do the footprints of ``a`` and ``b`` (boxes after yaw, discs for bottles and cans)
    overlap by more than a micrometre? Objects that merely touch do not."""
    round_a, round_b = a.shape is not Shape.BOX, b.shape is not Shape.BOX
    if round_a and round_b:
        d = math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1])
        return d < a.size[0] / 2 + b.size[0] / 2 - _TOUCH
    if round_a or round_b:
        circ, box = (a, b) if round_a else (b, a)
        dx, dy = circ.position[0] - box.position[0], circ.position[1] - box.position[1]
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        hx, hy = box.size[0] / 2, box.size[1] / 2
        if abs(lx) <= hx and abs(ly) <= hy:
            return True
        qx, qy = max(-hx, min(hx, lx)), max(-hy, min(hy, ly))
        return math.hypot(lx - qx, ly - qy) < circ.size[0] / 2 - _TOUCH
    pa, pb = _corners(a), _corners(b)
    for poly in (pa, pb):
        for k in range(2):
            edge = poly[k + 1] - poly[k]
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            ra, rb = pa @ axis, pb @ axis
            if min(ra.max(), rb.max()) - max(ra.min(), rb.min()) <= _TOUCH:
                return False
    return True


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
        close = cand[(d < rad[cand] + rad[i] - _TOUCH)
                     & (np.minimum(z1[cand], z1[i]) - np.maximum(z0[cand], z0[i]) > _TOUCH)]
        for j in sorted(int(v) for v in close):
            a, b = resolved[min(i, j)].spec, resolved[max(i, j)].spec
            if footprints_overlap(a, b):
                raise SceneError(
                    f"{where}: {_label(min(i, j), a)} and {_label(max(i, j), b)} overlap "
                    f"(footprints intersect at the same height); move one of them")


# ------------------------------------------------------------------------------ file form
class _Fields:
    """Strict reading of one mapping: typed getters and an error for unknown keys."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, Mapping):
            raise SceneError(f"{where} must be a mapping, got {type(data).__name__}")
        self.data = dict(data)
        self.where = where
        self.used: set[str] = set()

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = None) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def _path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def num(self, key: str, default: float | None = None) -> float:
        v = self.raw(key, default)
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise SceneError(f"{self._path(key)} must be a number, got {v!r}")
        return float(v)

    def int_(self, key: str, default: int | None = None) -> int:
        v = self.raw(key, default)
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if isinstance(v, bool) or not isinstance(v, int):
            raise SceneError(f"{self._path(key)} must be an integer, got {v!r}")
        return v

    def bool_(self, key: str, default: bool) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise SceneError(f"{self._path(key)} must be true or false, got {v!r}")
        return v

    def str_(self, key: str, default: str | None = None) -> str:
        v = self.raw(key, default)
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if not isinstance(v, str):
            raise SceneError(f"{self._path(key)} must be a string, got {v!r}")
        return v

    def vec(self, key: str, n: int, default: Iterable[float] | None = None) -> tuple[float, ...]:
        v = self.raw(key, None if default is None else list(default))
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if not isinstance(v, list | tuple) or len(v) != n or any(
                isinstance(e, bool) or not isinstance(e, int | float) for e in v):
            raise SceneError(f"{self._path(key)} must be a list of {n} numbers, got {v!r}")
        return tuple(float(e) for e in v)

    def color(self, key: str, default: RGB) -> RGB:
        return _parse_color(self.raw(key, list(default)), self._path(key))

    def sub(self, key: str) -> _Fields:
        return _Fields(self.raw(key, {}) or {}, self._path(key))

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise SceneError(
                f"{self.where or 'scene'}: unknown field(s) {', '.join(map(repr, unknown))} "
                f"(expected: {', '.join(sorted(self.used))})")


def _parse_color(v: Any, where: str) -> RGB:
    if not isinstance(v, list | tuple) or len(v) != 3 or any(
            isinstance(e, bool) or not isinstance(e, int) or not 0 <= e <= 255 for e in v):
        raise SceneError(f"{where} must be [r, g, b] with integers 0-255, got {v!r}")
    return (int(v[0]), int(v[1]), int(v[2]))


def _parse_pose(f: _Fields, optical: bool, default: Pose | None = None) -> Pose:
    has = [k for k in ("rotation", "rpy", "rpy_deg", "look_at") if f.has(k)]
    if len(has) > 1:
        raise SceneError(f"{f.where}: give only one of {', '.join(has)}")
    if not f.has("position") and default is not None and not has:
        return default
    pos = f.vec("position", 3)
    if not has:
        return Pose((pos[0], pos[1], pos[2]))
    key = has[0]
    if key == "look_at":
        if not optical:
            raise SceneError(f"{f.where}.look_at is for cameras; give rpy or rotation")
        up = f.vec("up", 3, (0.0, 0.0, 1.0))
        return Pose.look_at(pos, f.vec("look_at", 3), up)
    if key == "rotation":
        q = f.vec("rotation", 4)
        return Pose((pos[0], pos[1], pos[2]), (q[0], q[1], q[2], q[3]))
    rpy = f.vec(key, 3)
    if key == "rpy_deg":
        rpy = tuple(math.radians(v) for v in rpy)
    return Pose.from_rpy(pos, rpy, optical=optical)


def _parse_camera(f: _Fields, default: CameraSpec, depth: bool) -> CameraSpec:
    d = default
    try:
        cam = CameraSpec(
            frame_id=f.str_("frame_id", d.frame_id), width=f.int_("width", d.width),
            height=f.int_("height", d.height), fx=f.num("fx", d.fx), fy=f.num("fy", d.fy),
            cx=f.num("cx", d.cx), cy=f.num("cy", d.cy),
            pose=_parse_pose(f, optical=True, default=d.pose),
            rate_hz=f.num("rate_hz", d.rate_hz),
            distortion=f.vec("distortion", 5, d.distortion),
            depth_range=(_vec2(f.vec("depth_range", 2, d.depth_range))
                         if depth and d.depth_range is not None else None))
    except SceneError as err:
        raise SceneError(f"{f.where}: {err}") from err
    f.done()
    return cam


def _vec2(v: tuple[float, ...]) -> Vec2:
    return (v[0], v[1])


def _vec3(v: tuple[float, ...]) -> Vec3:
    return (v[0], v[1], v[2])


def _parse_object(raw: Any, where: str, catalogue: Mapping[str, ObjectModel]) -> ObjectSpec:
    f = _Fields(raw, where)
    model: ObjectModel | None = None
    if f.has("object"):
        ref = f.str_("object")
        try:
            model = find_model(ref, catalogue)
        except KeyError as err:
            raise SceneError(f"{where}.object: {err.args[0]}") from err
    try:
        name = f.str_("name", model.name if model else None)
        cats_raw = f.raw("categories", list(model.categories) if model else None)
        if cats_raw is None:
            raise SceneError(f"{where}.categories is required (or refer to a catalogue "
                             "object with 'object: NAME')")
        if not isinstance(cats_raw, list) or not all(isinstance(c, str) for c in cats_raw):
            raise SceneError(f"{where}.categories must be a list of strings")
        shape_raw = f.str_("shape", model.shape.value if model else None)
        try:
            shape = Shape(shape_raw)
        except ValueError as err:
            raise SceneError(f"{where}.shape: unknown shape {shape_raw!r} (expected one of "
                             f"{', '.join(s.value for s in Shape)})") from err
        size = f.vec("size", 3, model.size if model else None)
        colors_raw = f.raw("colors", [list(c) for c in model.colors] if model else
                           [[200, 200, 200]])
        if not isinstance(colors_raw, list) or not colors_raw:
            raise SceneError(f"{where}.colors must be a non-empty list of [r, g, b]")
        colors = tuple(_parse_color(c, f"{where}.colors[{k}]") for k, c in enumerate(colors_raw))
        if f.has("yaw") and f.has("yaw_deg"):
            raise SceneError(f"{where}: give yaw (radians) or yaw_deg, not both")
        yaw = math.radians(f.num("yaw_deg")) if f.has("yaw_deg") else f.num("yaw", 0.0)
        on = f.raw("on")
        if on is not None and (isinstance(on, bool) or not isinstance(on, int)):
            raise SceneError(f"{where}.on must be an object id or null, got {on!r}")
        spec = ObjectSpec(
            id=f.int_("id"), name=name, categories=tuple(cats_raw), shape=shape,
            size=_vec3(size), position=_vec2(f.vec("position", 2)), yaw=yaw, on=on,
            colors=colors, texture_seed=f.int_("texture_seed", 0),
            dark=f.bool_("dark", model.dark if model else False),
            specular=f.bool_("specular", model.specular if model else False))
    except SceneError as err:
        msg = str(err)
        raise SceneError(msg if msg.startswith(where) else f"{where}.{msg}") from err
    f.done()
    return spec


def scene_from_dict(data: Mapping[str, Any],
                    catalogue: Mapping[str, ObjectModel] | None = None) -> SceneSpec:
    """A scene from its file form (parsed YAML/JSON); see ``docs/scene-spec.md``."""
    cat = CATALOGUE if catalogue is None else catalogue
    f = _Fields(data, "")
    fmt = f.raw("format", SCENE_FORMAT)
    if fmt != SCENE_FORMAT:
        raise SceneError(f"format: unsupported scene format {fmt!r} (expected {SCENE_FORMAT!r})")
    name = f.str_("name", "scene")

    def section(key: str, build: Any) -> Any:
        sub = f.sub(key)
        try:
            value = build(sub)
        except SceneError as err:
            msg = str(err)
            raise SceneError(msg if msg.startswith(key) else f"{key}.{msg}") from err
        sub.done()
        return value

    dt, dr, dl, dn = TableSpec(), RoomSpec(), LightingSpec(), NoiseSpec()
    table = section("table", lambda s: TableSpec(
        center=_vec2(s.vec("center", 2, dt.center)), size=_vec2(s.vec("size", 2, dt.size)),
        height=s.num("height", dt.height), thickness=s.num("thickness", dt.thickness),
        leg_size=s.num("leg_size", dt.leg_size), leg_inset=s.num("leg_inset", dt.leg_inset),
        color=s.color("color", dt.color)))
    room = section("room", lambda s: RoomSpec(
        center=_vec2(s.vec("center", 2, dr.center)), size=_vec2(s.vec("size", 2, dr.size)),
        height=s.num("height", dr.height),
        wall_thickness=s.num("wall_thickness", dr.wall_thickness),
        wall_color=s.color("wall_color", dr.wall_color),
        floor_color=s.color("floor_color", dr.floor_color)))
    lighting = section("lighting", lambda s: LightingSpec(
        direction=_vec3(s.vec("direction", 3, dl.direction)),
        ambient=s.num("ambient", dl.ambient), intensity=s.num("intensity", dl.intensity)))

    def build_noise(s: _Fields) -> NoiseSpec:
        kw: dict[str, Any] = {}
        for fname in NoiseSpec.__dataclass_fields__:
            default = getattr(dn, fname)
            if isinstance(default, bool):
                kw[fname] = s.bool_(fname, default)
            elif isinstance(default, int):
                kw[fname] = s.int_(fname, default)
            else:
                kw[fname] = s.num(fname, default)
        return NoiseSpec(**kw)

    noise = section("noise", build_noise)

    def build_sensors(s: _Fields) -> SensorRig:
        d = SensorRig()
        kin = _parse_camera(s.sub("kinect"), d.kinect, depth=True)
        hi = _parse_camera(s.sub("camera_1394"), d.camera_1394, depth=False)
        lf = s.sub("laser")
        dlz = d.laser
        try:
            laser = LaserSpec(
                frame_id=lf.str_("frame_id", dlz.frame_id),
                pose=_parse_pose(lf, optical=False, default=dlz.pose),
                fov_deg=lf.num("fov_deg", dlz.fov_deg), beams=lf.int_("beams", dlz.beams),
                rate_hz=lf.num("rate_hz", dlz.rate_hz),
                range_min=lf.num("range_min", dlz.range_min),
                range_max=lf.num("range_max", dlz.range_max))
        except SceneError as err:
            raise SceneError(f"{lf.where}: {err}") from err
        lf.done()
        return SensorRig(kin, hi, laser, s.num("tf_rate_hz", d.tf_rate_hz))

    sensors = section("sensors", build_sensors)

    raw_objects = f.raw("objects", [])
    if not isinstance(raw_objects, list):
        raise SceneError("objects must be a list")
    objects = tuple(_parse_object(o, f"objects[{i}]", cat) for i, o in enumerate(raw_objects))

    raw_dialogue = f.raw("dialogue", [])
    if not isinstance(raw_dialogue, list):
        raise SceneError("dialogue must be a list")
    lines = []
    for i, raw in enumerate(raw_dialogue):
        lf = _Fields(raw, f"dialogue[{i}]")
        try:
            lines.append(DialogueLine(lf.num("time_s"), lf.str_("speaker"),  # type: ignore[arg-type]
                                      lf.str_("text"), lf.num("confidence", 1.0)))
        except SceneError as err:
            msg = str(err)
            raise SceneError(msg if msg.startswith("dialogue") else f"dialogue[{i}]: {msg}"
                             ) from err
        lf.done()
    seed = f.int_("seed", 0)
    start_ns = f.int_("start_ns", DEFAULT_START_NS)
    description = f.str_("description", "")
    f.done()
    return SceneSpec(name=name, objects=objects, seed=seed, start_ns=start_ns, table=table,
                     room=room, sensors=sensors, lighting=lighting, noise=noise,
                     dialogue=tuple(lines), description=description)


def _pose_dict(p: Pose) -> dict[str, Any]:
    return {"position": list(p.position), "rotation": list(p.rotation)}


def _camera_dict(c: CameraSpec) -> dict[str, Any]:
    out: dict[str, Any] = {"frame_id": c.frame_id, "width": c.width, "height": c.height,
                           "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy,
                           "distortion": list(c.distortion), "rate_hz": c.rate_hz,
                           **_pose_dict(c.pose)}
    if c.depth_range is not None:
        out["depth_range"] = list(c.depth_range)
    return out


def scene_to_dict(scene: SceneSpec) -> dict[str, Any]:
    """The complete, explicit file form of ``scene`` (catalogue references expanded)."""
    t, r, s, li = scene.table, scene.room, scene.sensors, scene.lighting
    return {
        "format": SCENE_FORMAT,
        "name": scene.name,
        "description": scene.description,
        "seed": scene.seed,
        "start_ns": scene.start_ns,
        "table": {"center": list(t.center), "size": list(t.size), "height": t.height,
                  "thickness": t.thickness, "leg_size": t.leg_size, "leg_inset": t.leg_inset,
                  "color": list(t.color)},
        "room": {"center": list(r.center), "size": list(r.size), "height": r.height,
                 "wall_thickness": r.wall_thickness, "wall_color": list(r.wall_color),
                 "floor_color": list(r.floor_color)},
        "sensors": {
            "kinect": _camera_dict(s.kinect),
            "camera_1394": _camera_dict(s.camera_1394),
            "laser": {"frame_id": s.laser.frame_id, **_pose_dict(s.laser.pose),
                      "fov_deg": s.laser.fov_deg, "beams": s.laser.beams,
                      "rate_hz": s.laser.rate_hz, "range_min": s.laser.range_min,
                      "range_max": s.laser.range_max},
            "tf_rate_hz": s.tf_rate_hz,
        },
        "lighting": {"direction": list(li.direction), "ambient": li.ambient,
                     "intensity": li.intensity},
        "noise": {k: getattr(scene.noise, k) for k in NoiseSpec.__dataclass_fields__},
        "objects": [
            {"id": o.id, "name": o.name, "categories": list(o.categories),
             "shape": o.shape.value, "size": list(o.size), "position": list(o.position),
             "yaw": o.yaw, "on": o.on, "colors": [list(c) for c in o.colors],
             "texture_seed": o.texture_seed, "dark": o.dark, "specular": o.specular}
            for o in scene.objects],
        "dialogue": [{"time_s": d.time_s, "speaker": Speaker(d.speaker).value, "text": d.text,
                      "confidence": d.confidence} for d in scene.dialogue],
    }


def _compact(scene: SceneSpec, full: dict[str, Any],
             catalogue: Mapping[str, ObjectModel]) -> dict[str, Any]:
    """``full`` without what the loader fills in: default values and catalogue fields."""
    default = scene_to_dict(SceneSpec("default", ()))
    out: dict[str, Any] = {"format": full["format"], "name": full["name"]}
    if full["description"]:
        out["description"] = full["description"]
    out["seed"], out["start_ns"] = full["seed"], full["start_ns"]

    def diff(have: dict[str, Any], base: dict[str, Any], pose: bool = False) -> dict[str, Any]:
        d = {k: v for k, v in have.items() if base.get(k) != v}
        if pose and ({"position", "rotation"} & d.keys()):  # a pose is written whole
            d["position"], d["rotation"] = have["position"], have["rotation"]
        return d

    for key in ("table", "room", "lighting", "noise"):
        d = diff(full[key], default[key])
        if d:
            out[key] = d
    sensors = {}
    for key in ("kinect", "camera_1394", "laser"):
        d = diff(full["sensors"][key], default["sensors"][key], pose=True)
        if d:
            sensors[key] = d
    if full["sensors"]["tf_rate_hz"] != default["sensors"]["tf_rate_hz"]:
        sensors["tf_rate_hz"] = full["sensors"]["tf_rate_hz"]
    if sensors:
        out["sensors"] = sensors
    objects = []
    for o, entry in zip(scene.objects, full["objects"], strict=True):
        model = catalogue.get(o.name)
        if model is None:
            objects.append(entry)
            continue
        ref = {"name": model.name, "categories": list(model.categories),
               "shape": model.shape.value, "size": list(model.size), "yaw": 0.0, "on": None,
               "colors": [list(c) for c in model.colors], "texture_seed": 0,
               "dark": model.dark, "specular": model.specular}
        short = {"id": o.id, "object": model.name, "position": entry["position"]}
        short.update({k: v for k, v in entry.items()
                      if k not in ("id", "name", "position") and ref.get(k) != v})
        objects.append(short)
    out["objects"] = objects
    out["dialogue"] = [{k: v for k, v in d.items() if k != "confidence" or v != 1.0}
                       for d in full["dialogue"]]
    return out


def dump_scene(scene: SceneSpec, fmt: str = "yaml", *, compact: bool = False,
               catalogue: Mapping[str, ObjectModel] | None = None) -> str:
    """The scene's file form as YAML (default) or JSON text; :func:`load_scene` reads both
    back to an equal :class:`SceneSpec`.

    ``compact`` leaves out default values and refers to catalogue objects by name
    (``object: porridge``), the form to write by hand; otherwise every field is explicit.
    """
    data = scene_to_dict(scene)
    if compact:
        data = _compact(scene, data, CATALOGUE if catalogue is None else catalogue)
    if fmt == "json":
        import json

        return json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    if fmt != "yaml":
        raise SceneError(f"unknown scene text format {fmt!r} (expected 'yaml' or 'json')")
    import yaml

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return str(yaml.dump(data, Dumper=dumper, sort_keys=False, allow_unicode=True, width=100,
                         default_flow_style=None))


def builtin_scene_names() -> tuple[str, ...]:
    """Names of the scenes shipped in ``sim/scenes/`` (e.g. ``table1``)."""
    return tuple(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))


def load_scene(source: str | Path,
               catalogue: Mapping[str, ObjectModel] | None = None) -> SceneSpec:
    """Read a scene from a built-in name (``"table1"``), a ``.yaml``/``.json`` file path,
    or YAML/JSON text.

    A :class:`~pathlib.Path` is always a file; a string is a built-in name if it is one,
    text if it spans several lines or starts with ``{``, a file path otherwise.
    """
    import yaml

    if isinstance(source, Path):
        text, origin = _read(source), str(source)
    elif source in builtin_scene_names():
        path = SCENES_DIR / f"{source}.yaml"
        text, origin = _read(path), f"built-in scene {source!r}"
    elif "\n" in source or source.lstrip().startswith("{"):
        text, origin = source, "scene text"
    else:
        path = Path(source)
        if not path.exists():
            raise SceneError(f"no scene file {source!r} and no built-in scene of that name "
                             f"(built-in: {', '.join(builtin_scene_names()) or 'none'})")
        text, origin = _read(path), str(path)
    data: Any = None
    if text.lstrip().startswith("{"):  # JSON (YAML 1.1 readers reject some JSON strings)
        import json

        try:
            data = json.loads(text)
        except json.JSONDecodeError:
            data = None  # a YAML flow mapping, perhaps
    if data is None:
        try:
            data = yaml.load(text, Loader=_loader())  # a SafeLoader subclass
        except yaml.YAMLError as err:
            raise SceneError(f"{origin}: not valid YAML/JSON: {err}") from err
    if not isinstance(data, Mapping):
        raise SceneError(f"{origin}: a scene must be a mapping with at least 'objects'")
    try:
        return scene_from_dict(data, catalogue)
    except SceneError as err:
        raise SceneError(f"{origin}: {err}") from err


def _loader() -> Any:
    """A safe YAML loader whose booleans are only true/false (YAML 1.2), so that keys
    and values such as ``on``, ``off``, ``yes`` and ``no`` stay strings."""
    import re

    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when available

    class _Loader(base):  # type: ignore[misc, valid-type]
        pass

    _Loader.yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    _Loader.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
        list("tTfF"))
    return _Loader


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as err:
        raise SceneError(f"cannot read scene file {str(path)!r}: {err.strerror}") from err
