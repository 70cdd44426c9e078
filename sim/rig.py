"""The simulated KeJia's sensor rig as scene data: cameras, the laser, the noise parameters.

:class:`CameraSpec` and :class:`LaserSpec` are what a scene file says about a sensor (its
pose in ``base_link``, intrinsics, rate); :class:`SensorRig` is KeJia's three sensors and
the ``/tf`` rate; :class:`NoiseSpec` the parameters of the noise models of
:mod:`sim.noise`. The sensor *models* that turn these into rays and calibrations are in
:mod:`sim.sensors`. Camera poses are the poses of their optical frames (z along the
viewing direction, x right, y down); units are metres, seconds, pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.errors import SceneError
from sim.limits import (
    MAX_CAMERA_RATE_HZ,
    MAX_DEPTH_M,
    MAX_EDGE_WIDTH_PX,
    MAX_IMAGE_PIXELS,
    MAX_IMAGE_SIDE_PX,
    MAX_LASER_BEAMS,
    MAX_LASER_RATE_HZ,
    MAX_NAME_CHARS,
    MAX_TF_RATE_HZ,
    MIN_RATE_HZ,
    check_finite,
    check_int,
    check_number,
    check_positive,
    check_text,
)
from sim.poses import Pose, Vec2

__all__ = ["CameraSpec", "LaserSpec", "NoiseSpec", "SensorRig", "beam_geometry"]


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
        check_text(self.frame_id, "frame_id", MAX_NAME_CHARS)
        for name in ("width", "height"):
            check_int(getattr(self, name), name, 1, MAX_IMAGE_SIDE_PX)
        if self.width * self.height > MAX_IMAGE_PIXELS:
            raise SceneError(f"width x height: {self.width} x {self.height} = "
                             f"{self.width * self.height} pixels, above the limit of "
                             f"{MAX_IMAGE_PIXELS}")
        for name in ("fx", "fy", "rate_hz"):
            check_positive((getattr(self, name),), 1, name)
        check_number(self.rate_hz, "rate_hz", MIN_RATE_HZ, MAX_CAMERA_RATE_HZ, "Hz")
        for name in ("cx", "cy"):
            check_finite((getattr(self, name),), 1, name)
        if len(self.distortion) != 5:
            raise SceneError("distortion must hold the five plumb-bob coefficients")
        check_finite(self.distortion, 5, "distortion")
        if self.depth_range is not None:
            check_positive(self.depth_range, 2, "depth_range")
            if self.depth_range[0] >= self.depth_range[1]:
                raise SceneError("depth_range must be (near, far) with near < far")
            check_number(self.depth_range[1], "depth_range[1]", 0.0, MAX_DEPTH_M, "m")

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
        check_text(self.frame_id, "laser.frame_id", MAX_NAME_CHARS)
        check_int(self.beams, "laser.beams", 2, MAX_LASER_BEAMS)
        for name in ("rate_hz", "range_min", "range_max"):
            check_positive((getattr(self, name),), 1, f"laser.{name}")
        check_number(self.rate_hz, "laser.rate_hz", MIN_RATE_HZ, MAX_LASER_RATE_HZ, "Hz")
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
        check_number(self.tf_rate_hz, "sensors.tf_rate_hz", MIN_RATE_HZ, MAX_TF_RATE_HZ, "Hz")
        frames = [self.kinect.frame_id, self.camera_1394.frame_id, self.laser.frame_id]
        if len(set(frames)) != 3 or "base_link" in frames:
            raise SceneError(f"sensor frame ids must be distinct and not base_link: {frames}")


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
        check_int(self.edge_width_px, "noise.edge_width_px", 0, MAX_EDGE_WIDTH_PX)

    def depth_sigma(self, z: np.ndarray | float) -> np.ndarray | float:
        """Axial standard deviation (metres) at depth ``z`` (metres)."""
        return self.depth_sigma_coeff * np.square(z) if self.enabled else 0.0 * np.square(z)
