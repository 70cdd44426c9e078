"""Real Kinect frames (PCL's test data in ../shared/data, skipped when absent).

The simulated Kinect's camera model must agree with PCL's own back-projection of real
frames, and real frames must survive the log format unchanged.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from recorder.logformat import CodecOptions, decode, encode
from recorder.samples import ColorImage, DepthImage
from recorder.topics import ImageCodec
from sim.sensors import PinholeCamera


def _frames(shared_data: Path) -> list[Path]:
    frames = sorted((shared_data / "pcl" / "kinect_frames").glob("*_depth.tiff"))
    if not frames:
        pytest.skip("no Kinect frames in the shared data")
    return frames


def _intrinsics(xml: Path) -> dict[str, float]:
    text = xml.read_text()
    depth = text[text.index("<depth>"):]
    return {k: float(re.search(rf"<{k}>([^<]+)</{k}>", depth).group(1))  # type: ignore[union-attr]
            for k in ("focal_length_x", "focal_length_y", "principal_point_x",
                      "principal_point_y", "z_multiplication_factor")}


def test_camera_model_matches_pcl_back_projection(shared_data: Path) -> None:
    import cv2
    import open3d as o3d

    for depth_path in _frames(shared_data):
        stem = str(depth_path)[: -len("_depth.tiff")]
        depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        assert depth.dtype == np.uint16 and depth.shape == (480, 640)
        k = _intrinsics(Path(stem + "_intrinsics.xml"))
        cam = PinholeCamera(640, 480, k["focal_length_x"], k["focal_length_y"],
                            k["principal_point_x"], k["principal_point_y"])
        ours = cam.ray_directions() * (depth.astype(np.float32) * k["z_multiplication_factor"]
                                       )[..., None]
        ref = o3d.t.io.read_point_cloud(stem + "_reference.pcd").point.positions.numpy()
        ref = ref.reshape(480, 640, 3)
        valid = depth > 0
        assert valid.mean() > 0.5
        assert np.isnan(ref[~valid]).all()  # PCL marks missing depth as NaN
        err = np.abs(ours[valid] - ref[valid])
        assert err.max() < 1e-5, f"{depth_path.name}: max error {err.max()} m"


@pytest.mark.parametrize("codec", [ImageCodec.RAW, ImageCodec.PNG])
def test_real_depth_survives_the_log_format_exactly(shared_data: Path, codec: ImageCodec) -> None:
    import cv2

    path = _frames(shared_data)[0]
    depth = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    back = decode(encode(DepthImage(1, "kinect_rgb", depth), CodecOptions(depth=codec)))
    assert isinstance(back, DepthImage)
    np.testing.assert_array_equal(back.data, depth)


@pytest.mark.parametrize("codec", [ImageCodec.RAW, ImageCodec.JPEG])
def test_real_rgb_survives_the_log_format(shared_data: Path, codec: ImageCodec) -> None:
    import cv2

    path = Path(str(_frames(shared_data)[0]).replace("_depth.tiff", "_rgb.tiff"))
    rgb = cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGR2RGB)
    back = decode(encode(ColorImage(1, "kinect_rgb", rgb), CodecOptions(rgb=codec)))
    assert isinstance(back, ColorImage)
    if codec is ImageCodec.RAW:
        np.testing.assert_array_equal(back.data, rgb)
    else:  # lossy, but close: mean absolute error of a few grey levels
        assert np.abs(back.data.astype(int) - rgb.astype(int)).mean() < 4.0
