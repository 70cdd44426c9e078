"""The robot's side of the Zenoh tests: KeJia samples as the ROS 2 messages its drivers
publish, CDR-encoded with rosbags, on rmw_zenoh key expressions, from a Zenoh peer that
listens on 127.0.0.1 only (no scouting)."""

from __future__ import annotations

import json
import socket
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore

from recorder.samples import CameraInfo, ColorImage, DepthImage, DialogueTurn, LaserScan, Transforms

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types

ROS_TOPICS = {"/kinect/rgb": "/camera/rgb/image_raw",
              "/kinect/depth": "/camera/depth_registered/image_raw",
              "/kinect/calibration": "/camera/rgb/camera_info", "/laser/scan": "/scan",
              "/tf": "/tf"}


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return int(port)


def peer_config(listen: list[str]) -> Any:
    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("connect/endpoints", "[]")
    return conf


def _header(ns: int, frame: str) -> Any:
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
        frame_id=frame)


def to_ros(sample: Any) -> tuple[str, Any]:
    """(ROS type, message) of a KeJia sample, as a ROS 2 driver would publish it."""
    if isinstance(sample, ColorImage):
        h, w, _ = sample.data.shape
        return "sensor_msgs/msg/Image", T["sensor_msgs/msg/Image"](
            header=_header(sample.capture_ns, sample.frame_id), height=h, width=w,
            encoding="rgb8", is_bigendian=0, step=w * 3, data=sample.data.reshape(-1).copy())
    if isinstance(sample, DepthImage):
        h, w = sample.data.shape
        return "sensor_msgs/msg/Image", T["sensor_msgs/msg/Image"](
            header=_header(sample.capture_ns, sample.frame_id), height=h, width=w,
            encoding="16UC1", is_bigendian=0, step=w * 2,
            data=sample.data.astype("<u2").view(np.uint8).reshape(-1).copy())
    if isinstance(sample, CameraInfo):
        return "sensor_msgs/msg/CameraInfo", T["sensor_msgs/msg/CameraInfo"](
            header=_header(sample.capture_ns, sample.frame_id), height=sample.height,
            width=sample.width, distortion_model=sample.distortion_model,
            d=np.array(sample.d, float), k=np.array(sample.k, float), r=np.eye(3).ravel(),
            p=np.zeros(12), binning_x=0, binning_y=0,
            roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0,
                                                       width=0, do_rectify=False))
    if isinstance(sample, LaserScan):
        n = sample.ranges.shape[0]
        return "sensor_msgs/msg/LaserScan", T["sensor_msgs/msg/LaserScan"](
            header=_header(sample.capture_ns, sample.frame_id), angle_min=sample.angle_min,
            angle_max=sample.angle_min + sample.angle_increment * (n - 1),
            angle_increment=sample.angle_increment, time_increment=0.0, scan_time=0.025,
            range_min=sample.range_min, range_max=sample.range_max,
            ranges=sample.ranges.astype(np.float32), intensities=sample.intensities)
    if isinstance(sample, Transforms):
        g = "geometry_msgs/msg/"
        return "tf2_msgs/msg/TFMessage", T["tf2_msgs/msg/TFMessage"](transforms=[
            T[g + "TransformStamped"](
                header=_header(sample.capture_ns, t.parent_frame_id),
                child_frame_id=t.child_frame_id,
                transform=T[g + "Transform"](
                    translation=T[g + "Vector3"](x=t.translation[0], y=t.translation[1],
                                                 z=t.translation[2]),
                    rotation=T[g + "Quaternion"](x=t.rotation[0], y=t.rotation[1],
                                                 z=t.rotation[2], w=t.rotation[3])))
            for t in sample.transforms])
    if isinstance(sample, DialogueTurn):
        return "std_msgs/msg/String", T["std_msgs/msg/String"](data=sample.text)
    raise TypeError(type(sample))


def key(ros_topic: str, msgtype: str, domain: int = 0) -> str:
    """The rmw_zenoh key expression of a topic."""
    pkg, _, name = msgtype.split("/")
    return f"{domain}/{ros_topic.strip('/')}/{pkg}::msg::dds_::{name}_/RIHS01_{'0' * 64}"


def cdr(sample: Any) -> tuple[str, bytes]:
    msgtype, msg = to_ros(sample)
    return msgtype, bytes(TS.serialize_cdr(msg, msgtype))
