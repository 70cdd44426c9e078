"""Perception on real third-party clouds (``../shared/data``; skipped when absent)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.perception.perceiver import perceive


@pytest.mark.slow
def test_real_table_and_mug(shared_data: Path) -> None:
    from replay.sensors import bundle_from_cloud, read_cloud

    cloud = read_cloud(shared_data / "pcl" / "table_scene_mug_stereo_textured.pcd")
    frame = perceive(bundle_from_cloud(cloud))
    assert frame.plane is not None and frame.frame == "table"
    assert frame.plane.inliers > 50000  # the table fills the lower half of the view
    # the mug: the largest object, a mug's size (8-13 cm across with the handle, 9-12 cm
    # tall), standing on the table
    mug = max(frame.objects, key=lambda o: o.points)
    w = max(mug.size[0], mug.size[1])
    assert 0.07 <= w <= 0.14 and 0.08 <= mug.size[2] <= 0.13, mug.size
    assert abs(mug.center[2] - mug.size[2] / 2) < 0.01


@pytest.mark.slow
def test_real_mosd_table_tops(shared_data: Path) -> None:
    """mOSD's labelled table tops: most objects are found with mask IoU >= 0.5 (plain
    RANSAC plus DBSCAN finds well under half of them)."""
    from replay.sensors import bundle_from_cloud, read_cloud

    found = total = 0
    for name in ("learn0.pcd", "learn23.pcd", "learn33.pcd"):  # boxes, a stack, cylinders
        cloud = read_cloud(shared_data / "mosd_learn" / name)
        frame = perceive(bundle_from_cloud(cloud))
        lab = cloud.fields["label"].astype(np.int64)
        obj = np.where(lab >= 20, lab // 10, 0)
        for k in np.unique(obj[obj > 0]):
            gm = obj == k
            best = max(((gm & o.mask.reshape(-1)).sum() / (gm | o.mask.reshape(-1)).sum()
                        for o in frame.objects), default=0.0)
            found += best >= 0.5
            total += 1
    assert total == 10 and found == 10


@pytest.mark.slow
@pytest.mark.parametrize("name,objects,iou", [("learn17.pcd", 2, 0.8), ("learn23.pcd", 3, 0.8),
                                              ("learn33.pcd", 5, 0.9), ("learn38.pcd", 4, 0.75)])
def test_real_stacks_of_boxes_and_containers(shared_data: Path, name: str, objects: int,
                                             iou: float) -> None:
    """mOSD's learn17, a flat box on a larger flat one, both seen on two faces and the
    top: the larger extent in x or y barely shrinks at the step, the footprint's area
    does. learn23, three boxes, the middle one turned on the lowest, each of the two
    seen on one face: the face turns at the step (``layer_heights(area=True)``).
    learn33 and learn38: cups and a bowl whose rim the sensor misses, their outside
    front and inside back one object each (``split.merge_nested``). Every object at
    mask IoU >= ``iou``."""
    from replay.sensors import bundle_from_cloud, read_cloud

    cloud = read_cloud(shared_data / "mosd_learn" / name)
    frame = perceive(bundle_from_cloud(cloud))
    lab = cloud.fields["label"].astype(np.int64)
    obj = np.where(lab >= 20, lab // 10, 0)
    assert len(frame.objects) == objects
    for k in np.unique(obj[obj > 0]):
        gm = obj == k
        best = max((gm & o.mask.reshape(-1)).sum() / (gm | o.mask.reshape(-1)).sum()
                   for o in frame.objects)
        assert best >= iou, (k, best)
