"""Poses of the simulated KeJia: rigid transforms in ``base_link`` and quaternion algebra.

A :class:`Pose` is the pose of a child frame in its parent (``p_parent = R @ p_child +
t``): ``position`` in metres and ``rotation`` a unit quaternion ``(x, y, z, w)``, the
order of :mod:`recorder.samples`. :func:`quaternion_matrix` is the one conversion of a
quaternion to a rotation matrix; the replay's ground-truth boxes use it too.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from sim.errors import SceneError
from sim.limits import check_finite

__all__ = ["Pose", "Quat", "Vec2", "Vec3", "quaternion_from_matrix", "quaternion_matrix"]

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]  # x, y, z, w (the order of recorder.samples)


def quaternion_matrix(q: Sequence[float]) -> np.ndarray:
    """The 3x3 rotation matrix of the unit quaternion ``q = (x, y, z, w)``."""
    x, y, z, w = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_matrix(r: np.ndarray) -> Quat:
    """The unit quaternion ``(x, y, z, w)`` of a 3x3 rotation matrix, ``w >= 0``."""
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
        check_finite(self.position, 3, "position")
        check_finite(self.rotation, 4, "rotation")
        n = math.sqrt(sum(v * v for v in self.rotation))
        if abs(n - 1.0) > 1e-6:
            raise SceneError(f"rotation must be a unit quaternion (x, y, z, w), norm is {n:.6g}")

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> Pose:
        m = np.asarray(matrix, dtype=float)
        t = m[:3, 3]
        return cls((float(t[0]), float(t[1]), float(t[2])), quaternion_from_matrix(m[:3, :3]))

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
        m = np.eye(4)
        m[:3, :3] = quaternion_matrix(self.rotation)
        m[:3, 3] = self.position
        return m
