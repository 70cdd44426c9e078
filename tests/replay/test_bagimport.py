"""kejia import: small ROS 1 and ROS 2 (sqlite3, MCAP) bags written with rosbags itself."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from kejia.cli import main
from recorder import topics
from recorder.samples import CameraInfo, ColorImage, DepthImage, DialogueTurn, LaserScan, Transforms
from replay.bagimport import BagImportError, TopicMap, import_bag
from replay.reader import open_recording

T0 = 1_700_000_000_000_000_000


def _messages(ts: Any) -> list[tuple[str, str, Any, int]]:
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]

    def header(ns: int, frame: str) -> Any:
        return Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame)

    rgb = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
    depth_m = np.full((4, 6), 0.8, np.float32)
    depth_m[0, 0] = np.nan
    out = [
        ("/camera/rgb/image_raw", "sensor_msgs/msg/Image",
         T["sensor_msgs/msg/Image"](header=header(T0, "kinect_rgb"), height=4, width=6,
                                    encoding="bgr8", is_bigendian=0, step=18,
                                    data=rgb[..., ::-1].reshape(-1).copy()), T0 + 1000),
        ("/camera/depth_registered/image", "sensor_msgs/msg/Image",
         T["sensor_msgs/msg/Image"](header=header(T0, "kinect_rgb"), height=4, width=6,
                                    encoding="32FC1", is_bigendian=0, step=24,
                                    data=depth_m.view(np.uint8).reshape(-1).copy()), T0 + 2000),
        ("/camera/rgb/camera_info", "sensor_msgs/msg/CameraInfo",
         T["sensor_msgs/msg/CameraInfo"](
             header=header(T0, "kinect_rgb"), height=4, width=6, distortion_model="plumb_bob",
             d=np.zeros(5), k=np.array([5.0, 0, 3, 0, 5.0, 2, 0, 0, 1]), r=np.eye(3).ravel(),
             p=np.zeros(12), binning_x=0, binning_y=0,
             roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0,
                                                        width=0, do_rectify=False)), T0 + 3000),
        ("/scan", "sensor_msgs/msg/LaserScan",
         T["sensor_msgs/msg/LaserScan"](header=header(T0, "laser"), angle_min=-1.0,
                                        angle_max=1.0, angle_increment=1.0, time_increment=0.0,
                                        scan_time=0.1, range_min=0.05, range_max=20.0,
                                        ranges=np.array([1.0, np.inf, 2.0], np.float32),
                                        intensities=np.zeros(3, np.float32)), T0 + 4000),
        ("/tf", "tf2_msgs/msg/TFMessage",
         T["tf2_msgs/msg/TFMessage"](transforms=[T["geometry_msgs/msg/TransformStamped"](
             header=header(T0, "base_link"), child_frame_id="kinect_rgb",
             transform=T["geometry_msgs/msg/Transform"](
                 translation=T["geometry_msgs/msg/Vector3"](x=0.1, y=0.0, z=1.2),
                 rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))]),
         T0 + 5000),
        ("/speech/recognized", "std_msgs/msg/String", T["std_msgs/msg/String"](data="I want food"),
         T0 + 6000),
        ("/joint_states", "std_msgs/msg/String", T["std_msgs/msg/String"](data="x"), T0 + 7000),
    ]
    return out


def _write_ros2(path: Path, storage: StoragePlugin) -> None:
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Writer2(path, version=9, storage_plugin=storage) as w:
        conns: dict[str, Any] = {}
        for topic, msgtype, msg, t in _messages(ts):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
            w.write(conns[topic], t, ts.serialize_cdr(msg, msgtype))


def _write_ros1(path: Path) -> None:
    ts = get_typestore(Stores.ROS1_NOETIC)
    # the store has no tf2_msgs: register it from its ROS 1 definition, as a bag would carry it
    ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                   "tf2_msgs/msg/TFMessage"))
    with Writer1(path) as w:
        conns: dict[str, Any] = {}
        for topic, msgtype, msg, t in _messages(get_typestore(Stores.ROS2_HUMBLE)):
            msgtype1 = msgtype
            msg1 = _as_ros1(ts, msg)
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype1, typestore=ts)
            w.write(conns[topic], t, ts.serialize_ros1(msg1, msgtype1))


def _as_ros1(ts: Any, msg: Any) -> Any:
    """The same message built from the ROS 1 store's types (Header has a seq there)."""
    name = msg.__msgtype__
    cls = ts.types[name]
    values = {}
    for f in cls.__dataclass_fields__:
        if f == "__msgtype__":
            continue
        if f == "seq":
            values[f] = 0
            continue
        v = getattr(msg, f) if hasattr(msg, f) else getattr(msg, f.lower())
        if hasattr(v, "__msgtype__"):
            v = _as_ros1(ts, v)
        elif isinstance(v, list):
            v = [_as_ros1(ts, x) if hasattr(x, "__msgtype__") else x for x in v]
        values[f] = v
    return cls(**values)


@pytest.mark.parametrize("kind", ["ros1", "ros2-sqlite3", "ros2-mcap"])
def test_a_bag_converts_to_the_log_format(kind: str, tmp_path: Path) -> None:
    bag = tmp_path / ("in.bag" if kind == "ros1" else "in_bag")
    if kind == "ros1":
        _write_ros1(bag)
    else:
        _write_ros2(bag, StoragePlugin.SQLITE3 if kind.endswith("sqlite3") else StoragePlugin.MCAP)
    out = tmp_path / "out.mcap"
    report = import_bag(bag, out)
    assert report.skipped == {"/joint_states": "std_msgs/msg/String: not in the topic mapping"}
    assert not report.failed
    with open_recording(out) as rec:
        got = {m.topic: m for m in rec.messages()}
    assert set(got) == {topics.KINECT_RGB, topics.KINECT_DEPTH, topics.KINECT_CALIBRATION,
                        topics.LASER_SCAN, topics.TF, topics.DIALOGUE}
    rgb = got[topics.KINECT_RGB].sample
    assert isinstance(rgb, ColorImage)
    assert np.array_equal(rgb.data, np.arange(72, dtype=np.uint8).reshape(4, 6, 3))
    assert got[topics.KINECT_RGB].publish_ns == T0 and got[topics.KINECT_RGB].log_ns == T0 + 1000
    depth = got[topics.KINECT_DEPTH].sample
    assert isinstance(depth, DepthImage) and depth.data[0, 0] == 0 and depth.data[1, 1] == 800
    info = got[topics.KINECT_CALIBRATION].sample
    assert isinstance(info, CameraInfo) and info.k[0] == 5.0 and info.width == 6
    scan = got[topics.LASER_SCAN].sample
    assert isinstance(scan, LaserScan) and scan.ranges[0] == 1.0 and np.isinf(scan.ranges[1])
    tf = got[topics.TF].sample
    assert isinstance(tf, Transforms) and tf.transforms[0].child_frame_id == "kinect_rgb"
    turn = got[topics.DIALOGUE].sample
    assert isinstance(turn, DialogueTurn) and turn.text == "I want food" and turn.speaker == "user"


def test_the_command_lists_what_it_skipped(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "in_bag"
    _write_ros2(bag, StoragePlugin.MCAP)
    mapping = tmp_path / "map.yaml"
    mapping.write_text("topics:\n  /speech/recognized: {topic: /dialogue, speaker: robot}\n")
    code = main(["import", str(bag), "-o", str(tmp_path / "o.mcap"), "--topic-map", str(mapping)])
    out = capsys.readouterr().out
    assert code == 0
    assert "wrote 1 message to" in out and "/scan: sensor_msgs/msg/LaserScan" in out


def test_bad_mappings_and_bags_are_named(tmp_path: Path) -> None:
    with pytest.raises(BagImportError, match="not a recorded KeJia topic"):
        TopicMap.loads("topics:\n  /a: /kb\n", "m.yaml")
    with pytest.raises(BagImportError, match="speaker"):
        TopicMap.loads("topics:\n  /a: {topic: /dialogue, speaker: dog}\n")
    with pytest.raises(BagImportError, match="does not exist"):
        import_bag(tmp_path / "absent.bag", tmp_path / "o.mcap")
