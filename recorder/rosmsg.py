"""ROS messages to samples of the KeJia log format: the one mapping of ``kejia import``
(bags, :mod:`replay.bagimport`) and of the live ROS 2 source (:mod:`recorder.live.zenoh_source`).

Messages are the ones :mod:`rosbags` deserialises (ROS 1 or ROS 2 field names):

- ``sensor_msgs/Image``: ``rgb8``/``bgr8``/``rgba8``/``bgra8``/``mono8`` -> colour image;
  ``16UC1``/``mono16`` (millimetres) and ``32FC1`` (metres, NaN = no reading) -> depth (mm);
- ``sensor_msgs/CompressedImage``: JPEG/PNG decoded (``compressedDepth``: its PNG);
- ``sensor_msgs/CameraInfo`` -> calibration; ``sensor_msgs/LaserScan`` -> scan;
- ``tf2_msgs/TFMessage`` -> transforms; ``std_msgs/String`` -> a dialogue turn of the
  rule's speaker.

The capture time of a message is its header stamp (:func:`stamp_ns`; the fallback, e.g.
the receive time, when the stamp is zero); frames lose a leading ``/``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from recorder.errors import RecorderError
from recorder.samples import (
    CameraInfo,
    ColorImage,
    DepthImage,
    DialogueTurn,
    LaserScan,
    Sample,
    Transform,
    Transforms,
)
from recorder.topics import TOPICS

__all__ = ["CONVERTERS", "TARGET_TYPES", "RosMessageError", "TopicRule", "convert",
           "stamp_ns"]


class RosMessageError(RecorderError, ValueError):
    """A ROS message that cannot become a sample (encoding, size, type)."""


@dataclass(frozen=True, slots=True)
class TopicRule:
    """Where one ROS topic goes: a KeJia topic, and for dialogue the speaker."""

    topic: str
    speaker: str = "user"
    confidence: float = 1.0


# ---------------------------------------------------------------------- conversions
def stamp_ns(msg: Any, fallback: int) -> int:
    header = getattr(msg, "header", None)
    if header is None:
        return fallback
    ns = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    return ns if ns > 0 else fallback


def _frame(msg: Any) -> str:
    header = getattr(msg, "header", None)
    return str(header.frame_id).lstrip("/") if header is not None else ""


def _image_array(msg: Any) -> np.ndarray:
    enc = str(msg.encoding)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    buf = np.asarray(msg.data, dtype=np.uint8)
    layouts = {"rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3), "rgba8": (np.uint8, 4),
               "bgra8": (np.uint8, 4), "mono8": (np.uint8, 1), "8UC1": (np.uint8, 1),
               "16UC1": (np.uint16, 1), "mono16": (np.uint16, 1), "32FC1": (np.float32, 1)}
    if enc not in layouts:
        raise RosMessageError(f"unsupported image encoding {enc!r} (supported: "
                             f"{', '.join(layouts)})")
    dtype, ch = layouts[enc]
    row = w * ch * np.dtype(dtype).itemsize
    if buf.size < step * h or step < row:
        raise RosMessageError(f"image {w}x{h} {enc} needs {row * h} bytes, has {buf.size}")
    rows = buf[: step * h].reshape(h, step)[:, :row].copy()
    big = bool(msg.is_bigendian) and np.dtype(dtype).itemsize > 1
    arr = rows.view(np.dtype(dtype).newbyteorder(">" if big else "<")).astype(dtype)
    arr = arr.reshape((h, w) if ch == 1 else (h, w, ch))
    if enc.startswith("bgr"):
        arr = arr[..., 2::-1]
    elif enc == "rgba8":
        arr = arr[..., :3]
    return np.ascontiguousarray(arr)


def _depth_mm(arr: np.ndarray) -> np.ndarray:
    if arr.dtype == np.float32:  # metres, NaN or 0 = no reading
        mm = np.nan_to_num(arr, nan=0.0, posinf=0.0, neginf=0.0) * 1000.0
        return np.clip(np.rint(mm), 0, 65535).astype(np.uint16)
    return arr.astype(np.uint16)


def _to_image(arr: np.ndarray, rule: TopicRule, ns: int, frame: str) -> Sample:
    spec = TOPICS[rule.topic]
    if spec.sample_type is DepthImage:
        if arr.ndim != 2:
            raise RosMessageError(f"{rule.topic} takes single-channel depth, got {arr.shape}")
        return DepthImage(ns, frame, _depth_mm(arr))
    if arr.ndim == 2:
        arr = np.repeat(arr.astype(np.uint8)[..., None], 3, axis=2)
    return ColorImage(ns, frame, arr.astype(np.uint8))


def _image(msg: Any, rule: TopicRule, ns: int) -> Sample:
    return _to_image(_image_array(msg), rule, ns, _frame(msg))


def _compressed(msg: Any, rule: TopicRule, ns: int) -> Sample:
    import cv2

    data = bytes(np.asarray(msg.data, dtype=np.uint8))
    if "compresseddepth" in str(msg.format).lower():  # a 12-byte header before the PNG
        start = data.find(b"\x89PNG")
        data = data[start:] if start >= 0 else data
    arr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if arr is None:
        raise RosMessageError(f"compressed image ({msg.format}) could not be decoded")
    if arr.ndim == 3:
        arr = cv2.cvtColor(arr, cv2.COLOR_BGRA2RGB if arr.shape[2] == 4 else cv2.COLOR_BGR2RGB)
    return _to_image(np.asarray(arr), rule, ns, _frame(msg))


def _camera_info(msg: Any, rule: TopicRule, ns: int) -> Sample:
    k = msg.k if hasattr(msg, "k") else msg.K  # ROS 2 / ROS 1 field names
    d = msg.d if hasattr(msg, "d") else msg.D
    return CameraInfo(ns, _frame(msg), int(msg.width), int(msg.height),
                      tuple(float(v) for v in k), tuple(float(v) for v in d),
                      str(msg.distortion_model) or "plumb_bob")


def _laser(msg: Any, rule: TopicRule, ns: int) -> Sample:
    ranges = np.asarray(msg.ranges, dtype=np.float32)
    ranges = np.where(np.isfinite(ranges) & (ranges > 0), ranges, np.float32(np.inf))
    intens = np.asarray(msg.intensities, dtype=np.float32)
    if intens.shape != ranges.shape:
        intens = np.zeros_like(ranges)
    return LaserScan(ns, _frame(msg), float(msg.angle_min), float(msg.angle_increment),
                     ranges.astype(np.float32), intens, float(msg.range_min),
                     float(msg.range_max))


def _tf(msg: Any, rule: TopicRule, ns: int) -> Sample:
    out = []
    stamp = None
    for t in msg.transforms:
        s = stamp_ns(t, ns)
        stamp = s if stamp is None else min(stamp, s)
        tr, q = t.transform.translation, t.transform.rotation
        out.append(Transform(str(t.header.frame_id).lstrip("/"), str(t.child_frame_id).lstrip("/"),
                             (float(tr.x), float(tr.y), float(tr.z)),
                             (float(q.x), float(q.y), float(q.z), float(q.w))))
    return Transforms(ns if stamp is None else stamp, tuple(out))


def _string(msg: Any, rule: TopicRule, ns: int) -> Sample:
    return DialogueTurn(ns, rule.speaker, str(msg.data),
                        rule.confidence if rule.speaker == "user" else 1.0)


CONVERTERS = {
    "sensor_msgs/msg/Image": _image,
    "sensor_msgs/msg/CompressedImage": _compressed,
    "sensor_msgs/msg/CameraInfo": _camera_info,
    "sensor_msgs/msg/LaserScan": _laser,
    "tf2_msgs/msg/TFMessage": _tf,
    "std_msgs/msg/String": _string,
}
"""ROS message type -> converter to a sample of the log format."""

TARGET_TYPES = {
    "sensor_msgs/msg/Image": (ColorImage, DepthImage),
    "sensor_msgs/msg/CompressedImage": (ColorImage, DepthImage),
    "sensor_msgs/msg/CameraInfo": (CameraInfo,),
    "sensor_msgs/msg/LaserScan": (LaserScan,),
    "tf2_msgs/msg/TFMessage": (Transforms,),
    "std_msgs/msg/String": (DialogueTurn,),
}


def convert(msgtype: str, msg: Any, rule: TopicRule, fallback_ns: int) -> Sample:
    """The sample of ``msg`` (of ROS type ``msgtype``, e.g. ``sensor_msgs/msg/LaserScan``)
    for ``rule``; :class:`RosMessageError` when the type cannot become ``rule.topic``."""
    if msgtype not in CONVERTERS or not any(
            TOPICS[rule.topic].sample_type is t for t in TARGET_TYPES[msgtype]):
        raise RosMessageError(f"{msgtype} cannot become {rule.topic}")
    return CONVERTERS[msgtype](msg, rule, stamp_ns(msg, fallback_ns))
