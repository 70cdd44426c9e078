from __future__ import annotations

import numpy as np

from pipeline.perception.frame import PinholeCamera
from pipeline.perception.geometry import (
    back_project,
    invert_pose,
    project,
    register_image,
    splat_mask,
    transform_points,
)
from tests.pipeline.perception._scenes import camera_pose


def test_back_projection_inverts_projection() -> None:
    cam = PinholeCamera(500.0, 510.0, 100.0, 80.0, 200, 160)
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 2.0, (160, 200)).astype(np.float32)
    depth[3, 4] = 0  # missing
    pose = camera_pose()
    cloud = back_project(depth, cam, pose).reshape(-1, 3)
    assert np.isnan(cloud[3 * 200 + 4]).all()
    ok = np.isfinite(cloud[:, 0])
    u, v, z = project(cloud[ok], cam, pose)
    vv, uu = np.nonzero(depth > 0)
    assert np.allclose(u, uu, atol=1e-3) and np.allclose(v, vv, atol=1e-3)
    assert np.allclose(z, depth[depth > 0], atol=1e-5)


def test_pose_inverse_and_transform() -> None:
    pose = camera_pose()
    p = np.array([[0.1, 0.2, 0.3]], dtype=np.float32)
    back = transform_points(transform_points(p, pose), invert_pose(pose))
    assert np.allclose(back, p, atol=1e-6)


def test_register_image_hidden_points_take_no_colour() -> None:
    cam = PinholeCamera(100.0, 100.0, 10.0, 10.0, 21, 21)
    pose = np.eye(4)  # camera frame = base frame
    image = np.zeros((21, 21, 3), np.uint8)
    image[10, 10] = (255, 0, 0)
    near = [0.0, 0.0, 1.0]
    far = [0.0, 0.0, 2.0]  # on the same ray, behind
    cols, seen = register_image(np.array([near, far, [np.nan] * 3]), image, cam, pose)
    assert seen.tolist() == [True, False, False]
    assert cols[0].tolist() == [255, 0, 0] and cols[1].tolist() == [0, 0, 0]


def test_splat_mask_nearest_point_wins() -> None:
    cam = PinholeCamera(100.0, 100.0, 10.0, 10.0, 21, 21)
    pts = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 1.0]])
    lab, val = splat_mask(pts, np.array([1, 2]), cam, np.eye(4), radius_px=1,
                          values=np.array([5.0, 7.0]))
    assert lab[10, 10] == 2 and lab[9, 11] == 2 and lab[0, 0] == 0
    assert val is not None and val[10, 10] == 7.0 and np.isnan(val[0, 0])


def test_splat_mask_keys_agree_with_the_pass_loop() -> None:
    """The integer-key z-buffer paints what the far-to-near passes paint, ties included
    (quantised depths), with points near and beyond the image border."""
    from pipeline.perception.geometry import _splat_loop

    cam = PinholeCamera(40.0, 40.0, 15.0, 12.0, 30, 24)
    rng = np.random.default_rng(3)
    z = rng.integers(4, 8, 3000) * 0.25
    pts = np.stack([rng.uniform(-0.6, 0.6, 3000) * z, rng.uniform(-0.5, 0.5, 3000) * z, z],
                   axis=1)
    lab = rng.integers(0, 5, 3000).astype(np.uint16)
    val = rng.uniform(0, 1, 3000).astype(np.float32)
    for r in (0, 1, 2):
        got_l, got_v = splat_mask(pts, lab, cam, np.eye(4), radius_px=r, values=val)
        u, v, zz = project(pts.astype(np.float32), cam, np.eye(4))
        ui, vi = np.floor(u + 0.5).astype(np.int64), np.floor(v + 0.5).astype(np.int64)
        want_l = np.zeros(cam.width * cam.height, np.uint16)
        want_v = np.full(cam.width * cam.height, np.nan, np.float32)
        _splat_loop(ui, vi, zz.astype(np.float32), lab, val, cam.width, cam.height, r,
                    want_l, want_v)
        assert np.array_equal(got_l.reshape(-1), want_l)
        assert got_v is not None and np.array_equal(got_v.reshape(-1), want_v, equal_nan=True)
        assert (got_l > 0).sum() > 100
