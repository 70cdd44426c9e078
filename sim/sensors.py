"""Sensor models of the simulated KeJia: pinhole cameras, the planar laser, frame conventions.

Frames (REP 103 / REP 105; the names are those of :mod:`recorder.topics`):

- ``base_link``: x forward, y left, z up, metres; the world frame of the simulator (the
  robot stands still at the origin during a session).
- Camera frames (``kinect_rgb``, ``camera1394``) are *optical* frames: x right, y down,
  z forward along the optical axis, so pixel ``(u, v)`` sees (before distortion) the ray
  ``((u - cx) / fx, (v - cy) / fy, 1)`` of the camera frame. The scene gives, and ``/tf``
  publishes, the pose of these optical frames in ``base_link`` directly.
- The ``laser`` frame is a body frame (x forward, y left, z up); beam ``i`` points at the
  bearing ``angle_min + i * angle_increment``, counter-clockwise from x, in its x-y plane.

Poses are :class:`sim.poses.Pose` (position, unit quaternion ``(x, y, z, w)``): the
pose of a child frame in its parent, mapping ``p_parent = R @ p_child + t``.

The Kinect v1 is a structured-light sensor: an infrared projector and an infrared camera
7.5 cm apart, the colour camera 2.5 cm from the infrared camera, all on the x axis of the
colour optical frame. Depth registered to the colour image exists only where the projected
pattern reaches the surface and the infrared camera sees it (:class:`KinectGeometry`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from recorder.samples import CameraInfo, Transform, Transforms
from recorder.topics import BASE_LINK
from sim.poses import Pose
from sim.rig import CameraSpec, LaserSpec, beam_geometry
from sim.scene import SceneSpec

__all__ = [
    "KINECT_V1",
    "KinectGeometry",
    "LaserModel",
    "PinholeCamera",
    "rotation_matrix",
    "sensor_transforms",
    "transform_points",
]


def rotation_matrix(pose: Pose) -> np.ndarray:
    """The 3x3 rotation of ``pose`` (child to parent)."""
    return pose.matrix()[:3, :3]


def transform_points(pose: Pose, points: np.ndarray) -> np.ndarray:
    """Map ``(..., 3)`` points from the child frame of ``pose`` into its parent frame."""
    m = pose.matrix()
    return np.asarray(points, dtype=float) @ m[:3, :3].T + m[:3, 3]


@dataclass(frozen=True, slots=True)
class PinholeCamera:
    """A pinhole camera with plumb-bob distortion ``(k1, k2, p1, p2, k3)``, as in ROS and
    OpenCV; intrinsics in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"focal lengths must be positive, got {self.fx}, {self.fy}")
        if len(self.distortion) != 5:
            raise ValueError("distortion must hold the five plumb-bob coefficients")

    @classmethod
    def from_spec(cls, spec: CameraSpec) -> PinholeCamera:
        return cls(spec.width, spec.height, spec.fx, spec.fy, spec.cx, spec.cy,
                   tuple(spec.distortion))

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> PinholeCamera:
        """Square pixels, principal point at the image centre, horizontal field of view."""
        f = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
        return cls(width, height, f, f, (width - 1) / 2, (height - 1) / 2)

    @property
    def k(self) -> tuple[float, ...]:
        return (self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)

    @property
    def hfov_deg(self) -> float:
        return math.degrees(2 * math.atan((self.width / 2) / self.fx))

    def scaled(self, factor: int) -> PinholeCamera:
        """The same camera sampled ``factor`` times more densely (for supersampling)."""
        return PinholeCamera(self.width * factor, self.height * factor, self.fx * factor,
                             self.fy * factor, (self.cx + 0.5) * factor - 0.5,
                             (self.cy + 0.5) * factor - 0.5, self.distortion)

    def camera_info(self, capture_ns: int, frame_id: str) -> CameraInfo:
        return CameraInfo(capture_ns=capture_ns, frame_id=frame_id, width=self.width,
                          height=self.height, k=self.k, d=tuple(self.distortion))

    def ray_directions(self) -> np.ndarray:
        """``(H, W, 3)`` float32 directions in the camera frame with z = 1.

        Cast with these (unnormalised) directions, the hit distance *is* the z-depth. With
        distortion, each pixel's normalised coordinates are undistorted first (the
        fixed-point iteration of OpenCV's ``undistortPoints``).
        """
        xd = (np.arange(self.width, dtype=np.float64) - self.cx) / self.fx
        yd = (np.arange(self.height, dtype=np.float64) - self.cy) / self.fy
        x, y = np.meshgrid(xd, yd)
        if any(self.distortion):
            x, y = self._undistort(x, y)
        d = np.empty((self.height, self.width, 3), dtype=np.float32)
        d[..., 0] = x
        d[..., 1] = y
        d[..., 2] = 1.0
        return d

    def _undistort(self, xd: np.ndarray, yd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k1, k2, p1, p2, k3 = self.distortion
        x, y = xd.copy(), yd.copy()
        for _ in range(20):
            r2 = x * x + y * y
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            x = (xd - dx) / radial
            y = (yd - dy) / radial
        return x, y

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """``(..., 2)`` pixel coordinates ``(u, v)`` of ``(..., 3)`` camera-frame points."""
        p = np.asarray(points_cam, dtype=float)
        x, y = p[..., 0] / p[..., 2], p[..., 1] / p[..., 2]
        if any(self.distortion):
            k1, k2, p1, p2, k3 = self.distortion
            r2 = x * x + y * y
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            x, y = (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                    y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)
        return np.stack([self.fx * x + self.cx, self.fy * y + self.cy], axis=-1)


@dataclass(frozen=True, slots=True)
class LaserModel:
    """A planar scanning range finder; beams evenly spaced over ``fov_deg``, centred on x."""

    beams: int = 1081
    fov_deg: float = 270.0
    range_min: float = 0.1
    range_max: float = 30.0

    def __post_init__(self) -> None:
        if self.beams < 2:
            raise ValueError(f"a laser needs at least two beams, got {self.beams}")
        if not 0 < self.fov_deg <= 360:
            raise ValueError(f"laser field of view must be in (0, 360], got {self.fov_deg}")

    @classmethod
    def from_spec(cls, spec: LaserSpec) -> LaserModel:
        return cls(spec.beams, spec.fov_deg, spec.range_min, spec.range_max)

    @property
    def angle_min(self) -> float:
        return beam_geometry(self.fov_deg, self.beams)[0]

    @property
    def angle_increment(self) -> float:
        return beam_geometry(self.fov_deg, self.beams)[1]

    def angles(self) -> np.ndarray:
        return self.angle_min + np.arange(self.beams) * self.angle_increment

    def ray_directions(self) -> np.ndarray:
        """``(N, 3)`` float32 unit directions in the laser frame (hit distance = range)."""
        a = self.angles()
        return np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=-1).astype(np.float32)


@dataclass(frozen=True, slots=True)
class KinectGeometry:
    """Where the Kinect's infrared projector and camera sit, in the colour optical frame.

    Seen from the sensor (looking out), the projector is on the right (+x) and the infrared
    camera on the left, the colour camera 2.5 cm right of the infrared camera: the
    shadow of a foreground object then falls on its left in the depth image, as on a real
    Kinect v1. ``baseline_m`` and ``focal_px`` (of the infrared camera) relate disparity and
    depth: ``z = focal_px * baseline_m / disparity_px``.
    """

    projector_x_m: float = 0.050
    ir_camera_x_m: float = -0.025
    baseline_m: float = 0.075
    focal_px: float = 580.0

    def projector_position(self, pose: Pose) -> np.ndarray:
        return transform_points(pose, np.array([self.projector_x_m, 0.0, 0.0]))

    def ir_camera_position(self, pose: Pose) -> np.ndarray:
        return transform_points(pose, np.array([self.ir_camera_x_m, 0.0, 0.0]))


KINECT_V1 = KinectGeometry()


def sensor_transforms(scene: SceneSpec, capture_ns: int) -> Transforms:
    """The ``base_link`` -> sensor transforms of ``scene``'s rig at ``capture_ns``."""
    return Transforms(capture_ns, tuple(
        Transform(BASE_LINK, frame, tuple(pose.position), tuple(pose.rotation))  # type: ignore[arg-type]
        for frame, pose in scene.transforms()))
