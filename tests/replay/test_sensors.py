from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from recorder.samples import CameraInfo, ColorImage, DepthImage, Transform, Transforms
from replay.sensors import (
    SensorError,
    TfBuffer,
    bundle_from_cloud,
    bundle_from_samples,
    read_cloud,
    read_intrinsics,
)

K = (525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0)


def _rot_z(deg: float) -> tuple[float, float, float, float]:
    a = math.radians(deg) / 2
    return (0.0, 0.0, math.sin(a), math.cos(a))


def test_tf_chain_and_inverse_edges() -> None:
    buf = TfBuffer()
    buf.add(Transforms(0, (Transform("base_link", "head", (1.0, 0.0, 0.0), _rot_z(90)),
                           Transform("cam", "head", (0.0, -2.0, 0.0), (0, 0, 0, 1)))))
    head = buf.lookup("base_link", "head")
    assert np.allclose(head[:3, 3], [1, 0, 0])
    cam = buf.lookup("base_link", "cam")  # through head, the second edge walked backwards
    assert np.allclose(cam @ [0, -2, 0, 1], head @ [0, 0, 0, 1])
    with pytest.raises(SensorError, match="no transform chain"):
        buf.lookup("base_link", "laser")


def test_bundle_from_samples_metres_and_pose() -> None:
    depth = np.full((480, 640), 1500, np.uint16)
    rgb = np.zeros((480, 640, 3), np.uint8)
    info = CameraInfo(0, "kinect_rgb", 640, 480, K)
    tf = Transforms(0, (Transform("base_link", "kinect_rgb", (0.0, 0.0, 1.3), (0, 0, 0, 1)),))
    b = bundle_from_samples(ColorImage(5, "kinect_rgb", rgb), DepthImage(5, "kinect_rgb", depth),
                            info, tf)
    assert b.stamp_ns == 5 and b.depth_m.dtype == np.float32 and b.depth_m[0, 0] == 1.5
    assert b.camera.fx == 525.0 and np.allclose(b.camera_to_base[:3, 3], [0, 0, 1.3])
    assert bundle_from_samples(ColorImage(5, "kinect_rgb", rgb),
                               DepthImage(5, "kinect_rgb", depth), info, None).camera_to_base \
        is None
    with pytest.raises(SensorError, match="do not match"):
        bundle_from_samples(ColorImage(5, "kinect_rgb", rgb[:10]),
                            DepthImage(5, "kinect_rgb", depth), info, tf)


def test_pcd_ascii_and_binary_read_the_same(tmp_path: Path) -> None:
    pts = np.array([[0.1, 0.2, 1.0], [np.nan, np.nan, np.nan], [0.3, -0.1, 2.0]], np.float32)
    rgb = np.array([(255 << 16) | (10 << 8) | 3, 0, 7], np.uint32)
    head = ("VERSION 0.7\nFIELDS x y z rgb label\nSIZE 4 4 4 4 4\nTYPE F F F U U\n"
            "COUNT 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n")
    body = "\n".join(f"{p[0]} {p[1]} {p[2]} {c} {i}" for i, (p, c) in enumerate(
        zip(pts, rgb, strict=True)))
    (tmp_path / "a.pcd").write_text(head + "DATA ascii\n" + body + "\n")
    rec = np.zeros(3, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4"),
                             ("label", "<u4")])
    rec["x"], rec["y"], rec["z"], rec["rgb"], rec["label"] = (*pts.T, rgb, np.arange(3))
    (tmp_path / "b.pcd").write_bytes((head + "DATA binary\n").encode() + rec.tobytes())
    for name in ("a.pcd", "b.pcd"):
        c = read_cloud(tmp_path / name)
        assert np.allclose(c.points, pts, equal_nan=True) and c.shape is None
        assert c.colours is not None and c.colours[0].tolist() == [255, 10, 3]
        assert c.fields["label"].tolist() == [0, 1, 2]


def test_real_pcd_binary_compressed_is_organised(shared_data: Path) -> None:
    c = read_cloud(shared_data / "pcl" / "table_scene_mug_stereo_textured.pcd")
    assert c.shape == (480, 640) and c.points.shape == (307200, 3)
    assert 0.5 < np.isfinite(c.points[:, 2]).mean() < 1
    b = bundle_from_cloud(c)  # intrinsics fitted to the organised cloud
    assert b.depth_m.shape == (480, 640) and b.camera.fx > 0


def test_intrinsics_formats(tmp_path: Path, shared_data: Path) -> None:
    xml = next((shared_data / "pcl" / "kinect_frames").glob("*_intrinsics.xml"))
    assert read_intrinsics(xml) == (525.0, 525.0, 320.0, 240.0, 0.001)
    (tmp_path / "k.json").write_text('{"K": [500, 0, 300, 0, 510, 200, 0, 0, 1]}')
    assert read_intrinsics(tmp_path / "k.json") == (500.0, 510.0, 300.0, 200.0, None)
    (tmp_path / "k.yaml").write_text("camera_matrix:\n  data: [1, 0, 2, 0, 3, 4, 0, 0, 1]\n")
    assert read_intrinsics(tmp_path / "k.yaml")[:4] == (1.0, 3.0, 2.0, 4.0)
    (tmp_path / "bad.json").write_text('{"fx": 1}')
    with pytest.raises(SensorError, match="bad intrinsics"):
        read_intrinsics(tmp_path / "bad.json")
