from __future__ import annotations

import numpy as np

from pipeline.perception.frame import PinholeCamera
from pipeline.perception.geometry import (
    back_project,
    back_project_grid,
    back_project_pixels,
    column_percentiles,
    invert_pose,
    plane_in_camera,
    project,
    put_rows,
    register_image,
    splat_mask,
    take_rows,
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


def test_grid_and_pixel_back_projection_match_the_full_one() -> None:
    cam = PinholeCamera(525.0, 525.0, 319.5, 239.5, 64, 48)
    rng = np.random.default_rng(3)
    depth = rng.uniform(0.5, 2.0, cam.shape).astype(np.float32)
    depth[5, 7] = np.nan
    pose = camera_pose()
    full = back_project(depth, cam, pose)
    grid = back_project_grid(depth[::2, ::2], cam, 2, pose).reshape(24, 32, 3)
    np.testing.assert_allclose(grid, full[::2, ::2], atol=1e-5)
    pix = np.array([0, 5, 47 * 64 + 63, 5 * 64 + 7])
    got = back_project_pixels(depth, pix, cam, pose)
    np.testing.assert_allclose(got[:3], full.reshape(-1, 3)[pix[:3]], atol=1e-5)
    assert np.isnan(got[3]).all()


def test_plane_in_camera_keeps_signed_distances() -> None:
    pose = camera_pose()
    n, d = np.array([0.0, 0.0, 1.0]), -0.75  # the table plane z = 0.75 in base_link
    nc, dc = plane_in_camera(n, d, pose)
    p_cam = np.array([[0.1, 0.2, 1.0], [-0.3, 0.4, 1.7]])
    p_base = transform_points(p_cam, pose)
    np.testing.assert_allclose(p_cam @ nc + dc, p_base @ n + d, atol=1e-6)


def test_column_percentiles_are_numpy_percentiles() -> None:
    p = np.random.default_rng(0).normal(size=(1001, 3)).astype(np.float32)
    q = (0.5, 5, 50, 95, 99.5)
    np.testing.assert_allclose(column_percentiles(p, q), np.percentile(p, q, axis=0),
                               rtol=1e-6)
    assert column_percentiles(p[:1], (5, 95)).tolist() == [p[0].tolist()] * 2


def test_take_and_put_rows_are_row_indexing() -> None:
    rng = np.random.default_rng(5)
    pts = rng.normal(size=(50, 3)).astype(np.float32)
    pts[7] = np.nan
    idx = np.array([3, 7, 7, 49, 0])
    assert np.array_equal(take_rows(pts, idx), pts[idx], equal_nan=True)
    mask = rng.random(50) < 0.5
    assert np.array_equal(take_rows(pts, mask), pts[mask], equal_nan=True)
    assert np.array_equal(take_rows(pts.T, [2, 0]), pts.T[[2, 0]], equal_nan=True)  # F-order
    out, ref = np.zeros((50, 3), np.float32), np.zeros((50, 3), np.float32)
    put_rows(out, idx[[0, 1, 3, 4]], pts[:4])
    ref[idx[[0, 1, 3, 4]]] = pts[:4]
    assert np.array_equal(out, ref, equal_nan=True)


def test_column_mean_is_numpy_mean_bit_for_bit() -> None:
    from pipeline.perception.geometry import column_mean

    rng = np.random.default_rng(7)
    for n, k, dtype in ((1, 3, np.float32), (5000, 3, np.float32), (70000, 3, np.float64),
                        (999, 2, np.float64), (300, 1, np.float32)):
        p = (rng.normal(0, 1, (n, k)) * 3 + rng.normal(0, 5, k)).astype(dtype)
        want = np.mean(p, axis=0)
        got = column_mean(p)
        assert got.dtype == want.dtype and got.tobytes() == want.tobytes()
    strided = rng.normal(0, 1, (400, 6)).astype(np.float32)[:, ::2]  # not contiguous
    assert column_mean(strided).tobytes() == np.mean(strided, axis=0).tobytes()
