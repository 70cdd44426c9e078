"""Typed sensor samples: what sources produce and what the log format encodes.

A source never builds protobuf messages; it yields ``(topic, sample)`` pairs of these
records and the log format (:mod:`recorder.logformat`) turns them into messages. Every
sample carries its capture time in nanoseconds since the Unix epoch (``capture_ns``,
written as the MCAP ``publish_time``) and the frame it is expressed in.

Images are numpy arrays: colour ``(H, W, 3) uint8`` in RGB order, depth ``(H, W) uint16``
in millimetres (0 = no reading), instance masks ``(H, W) uint16`` (0 = background).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "CameraInfo",
    "ColorImage",
    "DepthImage",
    "DialogueTurn",
    "GroundTruth",
    "GroundTruthObject",
    "LaserScan",
    "Sample",
    "Transform",
    "Transforms",
]

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # x, y, z, w


@dataclass(frozen=True, slots=True, eq=False)
class ColorImage:
    capture_ns: int
    frame_id: str
    data: np.ndarray  # (H, W, 3) uint8, RGB


@dataclass(frozen=True, slots=True, eq=False)
class DepthImage:
    capture_ns: int
    frame_id: str
    data: np.ndarray  # (H, W) uint16, millimetres, 0 = missing


@dataclass(frozen=True, slots=True)
class CameraInfo:
    """Pinhole intrinsics; ``k`` is the row-major 3x3 matrix, ``d`` the plumb-bob coefficients."""

    capture_ns: int
    frame_id: str
    width: int
    height: int
    k: tuple[float, ...]
    d: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    distortion_model: str = "plumb_bob"


@dataclass(frozen=True, slots=True, eq=False)
class LaserScan:
    """A planar scan in its own frame: beam i at ``angle_min + i * angle_increment``."""

    capture_ns: int
    frame_id: str
    angle_min: float
    angle_increment: float
    ranges: np.ndarray  # (N,) float32 metres, inf = no return
    intensities: np.ndarray  # (N,) float32
    range_min: float = 0.02
    range_max: float = 30.0


@dataclass(frozen=True, slots=True)
class Transform:
    parent_frame_id: str
    child_frame_id: str
    translation: Vec3
    rotation: Quat


@dataclass(frozen=True, slots=True)
class Transforms:
    capture_ns: int
    transforms: tuple[Transform, ...]


@dataclass(frozen=True, slots=True)
class DialogueTurn:
    """One utterance; ``confidence`` is the ASR confidence for the user, 1.0 for the robot."""

    capture_ns: int
    speaker: str  # "user" or "robot"
    text: str
    confidence: float = 1.0


@dataclass(frozen=True, slots=True)
class GroundTruthObject:
    """A simulated object: pose of its box centre in base_link, extents in metres."""

    id: int
    name: str
    categories: tuple[str, ...]
    shape: str  # "box", "bottle", "can"
    position: Vec3
    rotation: Quat
    size: Vec3
    supported_by: int | None = None  # id of the object it stands on, None for the table


@dataclass(frozen=True, slots=True, eq=False)
class GroundTruth:
    """Simulation ground truth for one Kinect frame; ``instance_mask`` holds object ids."""

    capture_ns: int
    frame_id: str
    objects: tuple[GroundTruthObject, ...]
    instance_mask: np.ndarray  # (H, W) uint16, registered to the Kinect colour image


Sample = (ColorImage | DepthImage | CameraInfo | LaserScan | Transforms | DialogueTurn
          | GroundTruth)
