from __future__ import annotations

import numpy as np
import pytest

from pipeline.perception.frame import PerceptionConfig, PerceptionError
from pipeline.perception.geometry import back_project
from pipeline.perception.table import above_table, find_table, hull_xy, table_frame
from tests.pipeline.perception._scenes import render


def _cloud(bundle):
    return back_project(bundle.depth_m, bundle.camera, bundle.camera_to_base).reshape(-1, 3)


def test_table_found_level_at_its_height_and_objects_above_it() -> None:
    bundle, inst = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10))], table_height=0.72)
    cfg = PerceptionConfig()
    res = find_table(_cloud(bundle), cfg, up=(0, 0, 1), max_tilt_deg=15,
                     height_range=cfg.table_height_range_m, image_shape=bundle.camera.shape)
    assert res.plane is not None
    assert res.plane.tilt_deg < 0.5 and abs(res.plane.height - 0.72) < 0.003
    mask, _ = above_table(_cloud(bundle), res.plane, cfg)
    # the box's pixels are above the table, the table's and floor's are not
    box = inst.reshape(-1) == 1
    assert mask[box].mean() > 0.85 and not mask[~box].any()


def test_floor_is_not_a_table() -> None:
    # nothing but the floor (the table is out of view): no table at floor height
    bundle, _ = render([], table_x=(5.0, 5.1), table_y=(5.0, 5.1))
    cfg = PerceptionConfig()
    res = find_table(_cloud(bundle), cfg, up=(0, 0, 1), max_tilt_deg=15,
                     height_range=cfg.table_height_range_m, image_shape=bundle.camera.shape)
    assert res.plane is None and "height" in res.reason


def test_unposed_frame_from_the_plane() -> None:
    bundle, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10))])
    cam_cloud = back_project(bundle.depth_m, bundle.camera).reshape(-1, 3)
    cfg = PerceptionConfig()
    res = find_table(cam_cloud, cfg, up=(0, -1, 0), max_tilt_deg=cfg.unposed_tilt_deg,
                     image_shape=bundle.camera.shape)
    assert res.plane is not None
    pose = table_frame(res.plane)
    # the table's normal becomes z, the optical axis points along +x on the table
    assert np.allclose(pose[:3, :3] @ np.array(res.plane.normal), [0, 0, 1], atol=1e-9)
    ax = pose[:3, :3] @ np.array([0.0, 0.0, 1.0])
    assert ax[0] > 0.5 and abs(ax[1]) < 1e-6


@pytest.mark.slow
def test_ransac_backends_agree() -> None:
    bundle, _ = render([])
    cloud = _cloud(bundle)
    planes = []
    for ransac in ("numpy", "open3d"):
        cfg = PerceptionConfig(ransac=ransac)
        res = find_table(cloud, cfg, up=(0, 0, 1), max_tilt_deg=15,
                         height_range=cfg.table_height_range_m, image_shape=(480, 640))
        assert res.plane is not None
        planes.append(res.plane.height)
    assert abs(planes[0] - planes[1]) < 1e-3


def test_ransac_stops_when_the_plane_is_certain() -> None:
    from pipeline.perception.table import _needed_iterations, _ransac_numpy

    rng = np.random.default_rng(2)
    plane = np.column_stack([rng.uniform(-1, 1, (1500, 2)), np.full(1500, 0.75)])
    clutter = rng.uniform(-1, 1, (500, 3))
    pts = np.vstack([plane, clutter])
    model, inl = _ransac_numpy(pts, 0.01, 500, 0, 0.999)
    assert abs(abs(model[2]) - 1) < 1e-6 and len(inl) >= 1500
    # three quarters inliers: 13 draws make an all-inlier draw 99.9 % certain
    assert 12 < _needed_iterations(0.75, 0.999) < 13
    assert _needed_iterations(0.0, 0.999) == float("inf")
    with pytest.raises(PerceptionError, match="plane_confidence"):
        PerceptionConfig(plane_confidence=1.0)


def test_table_outline_of_many_points_is_that_of_all_of_them() -> None:
    # the hull candidates' rectangle is OpenCV's rectangle of every point
    import cv2

    rng = np.random.default_rng(8)
    for k in range(20):
        pts = rng.uniform(-1, 1, (3000, 2)) * (0.3 + k / 10, 1.0)
        pts = np.round(pts, 2 if k % 2 else 6).astype(np.float32)  # lattice ties too
        ref = cv2.boxPoints(cv2.minAreaRect(pts.reshape(-1, 1, 2)))
        assert np.array_equal(hull_xy(pts).astype(np.float32), ref)
