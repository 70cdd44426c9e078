"""Poses: the one quaternion-to-matrix conversion and its inverse."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sim import Pose, quaternion_matrix
from sim.poses import quaternion_from_matrix

_ANGLE = st.floats(-math.pi, math.pi)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(roll=_ANGLE, pitch=_ANGLE, yaw=_ANGLE)
def test_quaternion_and_matrix_are_inverse(roll: float, pitch: float, yaw: float) -> None:
    pose = Pose.from_rpy((0.1, 0.2, 0.3), (roll, pitch, yaw))
    r = quaternion_matrix(pose.rotation)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) > 0
    np.testing.assert_allclose(quaternion_from_matrix(r), pose.rotation, atol=1e-12)
    np.testing.assert_array_equal(pose.matrix()[:3, :3], r)


def test_known_rotations() -> None:
    half = math.sqrt(0.5)
    np.testing.assert_allclose(quaternion_matrix((0.0, 0.0, half, half)),
                               [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)  # 90 deg yaw
    np.testing.assert_array_equal(quaternion_matrix((0, 0, 0, 1)), np.eye(3))
