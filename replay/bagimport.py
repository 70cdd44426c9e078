"""``kejia import BAG -o OUT.mcap``: ROS 1 and ROS 2 bags into the KeJia log format.

Bags are read with ``rosbags`` (ROS 1 ``.bag``; ROS 2 folders in sqlite3 or MCAP storage,
through :class:`rosbags.highlevel.AnyReader`). A topic mapping (:class:`TopicMap`, a YAML
file; the default is ``replay/bagmap.yaml``, documented in ``docs/replay.md``) says which
ROS topic becomes which KeJia topic; the message type decides the conversion:

- ``sensor_msgs/Image``: ``rgb8``/``bgr8``/``rgba8``/``bgra8``/``mono8`` -> colour image;
  ``16UC1``/``mono16`` (millimetres) and ``32FC1`` (metres, NaN = no reading) -> depth (mm);
- ``sensor_msgs/CompressedImage``: JPEG/PNG decoded (``compressedDepth``: its PNG);
- ``sensor_msgs/CameraInfo`` -> calibration; ``sensor_msgs/LaserScan`` -> scan;
- ``tf2_msgs/TFMessage`` -> transforms; ``std_msgs/String`` -> a dialogue turn of the
  mapping's speaker.

The log time of every message is the bag's receive time, the capture time its header
stamp (the receive time when the stamp is zero). Topics not in the mapping, and mapped
topics of a type the mapping cannot convert, are listed in the :class:`ImportReport` and
skipped. The output is written through :func:`recorder.atomic.atomic_output`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap_protobuf.schema import build_file_descriptor_set

from recorder.atomic import atomic_output
from recorder.logformat import MESSAGE_CLASSES, LogFormatError, channel_metadata, serialize
from recorder.mcapfile import ChunkedMcapWriter, Compression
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
from replay.errors import ReplayError

__all__ = ["CONVERTERS", "BagImportError", "ImportReport", "TopicMap", "TopicRule",
           "import_bag"]


class BagImportError(ReplayError):
    """A bag or a topic mapping that cannot be read."""


@dataclass(frozen=True, slots=True)
class TopicRule:
    """Where one ROS topic goes: a KeJia topic, and for dialogue the speaker."""

    topic: str
    speaker: str = "user"
    confidence: float = 1.0


@dataclass(frozen=True, slots=True)
class TopicMap:
    """ROS topic -> :class:`TopicRule`; :meth:`loads` reads the YAML form."""

    rules: Mapping[str, TopicRule]

    @classmethod
    def default(cls) -> TopicMap:
        text = resources.files("replay").joinpath("bagmap.yaml").read_text(encoding="utf-8")
        return cls.loads(text, "the default topic mapping")

    @classmethod
    def loads(cls, text: str, name: str = "topic mapping") -> TopicMap:
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as err:
            raise BagImportError(f"{name} is not valid YAML: {err}") from err
        topics = data.get("topics") if isinstance(data, dict) else None
        if not isinstance(topics, dict):
            raise BagImportError(f"{name} needs a 'topics' mapping of ROS topic -> KeJia topic")
        rules: dict[str, TopicRule] = {}
        for ros, value in topics.items():
            where = f"{name}: topics.{ros}"
            if isinstance(value, str):
                rule = TopicRule(value)
            elif isinstance(value, dict) and isinstance(value.get("topic"), str):
                speaker = str(value.get("speaker", "user"))
                if speaker not in ("user", "robot"):
                    raise BagImportError(f"{where}.speaker must be user or robot, not {speaker!r}")
                try:
                    conf = float(value.get("confidence", 1.0))
                except (TypeError, ValueError) as err:
                    raise BagImportError(f"{where}.confidence must be a number") from err
                rule = TopicRule(value["topic"], speaker, conf)
            else:
                raise BagImportError(f"{where} must be a KeJia topic or {{topic: ..., "
                                     "speaker: ...}")
            if rule.topic not in TOPICS or TOPICS[rule.topic].sample_type is None:
                known = ", ".join(t for t, s in TOPICS.items() if s.sample_type is not None)
                raise BagImportError(f"{where}: {rule.topic!r} is not a recorded KeJia topic "
                                     f"(known: {known})")
            rules[str(ros)] = rule
        return cls(rules)


@dataclass(slots=True)
class ImportReport:
    """What an import wrote and skipped."""

    output: Path
    written: dict[str, int] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)  # ROS topic -> type and why
    failed: dict[str, str] = field(default_factory=dict)   # ROS topic -> first error

    def lines(self) -> list[str]:
        total = sum(self.written.values())
        out = [f"wrote {total} message{'s' if total != 1 else ''} to {self.output}"]
        out += [f"  {t}: {n}" for t, n in sorted(self.written.items())]
        if self.skipped:
            out.append(f"skipped {len(self.skipped)} topic{'s' if len(self.skipped) != 1 else ''}"
                       " (not in the topic mapping, or of a type it cannot convert):")
            out += [f"  {t}: {why}" for t, why in sorted(self.skipped.items())]
        for t, err in sorted(self.failed.items()):
            out.append(f"  messages of {t} not converted: {err}")
        return out


# ---------------------------------------------------------------------- conversions
def _stamp(msg: Any, fallback: int) -> int:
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
        raise BagImportError(f"unsupported image encoding {enc!r} (supported: "
                             f"{', '.join(layouts)})")
    dtype, ch = layouts[enc]
    row = w * ch * np.dtype(dtype).itemsize
    if buf.size < step * h or step < row:
        raise BagImportError(f"image {w}x{h} {enc} needs {row * h} bytes, has {buf.size}")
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
            raise BagImportError(f"{rule.topic} takes single-channel depth, got {arr.shape}")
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
        raise BagImportError(f"compressed image ({msg.format}) could not be decoded")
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
        s = _stamp(t, ns)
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

_TARGET_TYPES = {
    "sensor_msgs/msg/Image": (ColorImage, DepthImage),
    "sensor_msgs/msg/CompressedImage": (ColorImage, DepthImage),
    "sensor_msgs/msg/CameraInfo": (CameraInfo,),
    "sensor_msgs/msg/LaserScan": (LaserScan,),
    "tf2_msgs/msg/TFMessage": (Transforms,),
    "std_msgs/msg/String": (DialogueTurn,),
}


# ---------------------------------------------------------------------- the import
class _Writer:
    def __init__(self, stream: Any, metadata: Mapping[str, str]) -> None:
        self.mcap = ChunkedMcapWriter(stream, compression=Compression.ZSTD,
                                      library="kejia import")
        self.mcap.add_metadata("recording", dict(metadata))
        self.channels: dict[tuple[str, str], int] = {}
        self.schemas: dict[str, int] = {}
        self.sequence: dict[str, int] = {}

    def write(self, topic: str, sample: Sample, log_ns: int) -> None:
        cls, parts = serialize(sample)
        schema = cls.DESCRIPTOR.full_name
        if schema not in MESSAGE_CLASSES:  # pragma: no cover - every sample has one
            raise LogFormatError(f"no schema {schema}")
        key = (topic, schema)
        if key not in self.channels:
            if schema not in self.schemas:
                self.schemas[schema] = self.mcap.register_schema(
                    schema, "protobuf", build_file_descriptor_set(cls).SerializeToString())
            self.channels[key] = self.mcap.register_channel(
                topic, "protobuf", self.schemas[schema], channel_metadata(sample))
        seq = self.sequence.get(topic, 0)
        self.sequence[topic] = seq + 1
        self.mcap.add_message(self.channels[key], log_ns, int(sample.capture_ns), seq, parts)


def import_bag(bag: str | os.PathLike[str], output: str | os.PathLike[str],
               topic_map: TopicMap | None = None) -> ImportReport:
    """Convert ``bag`` (a ROS 1 ``.bag`` file or a ROS 2 bag folder) into ``output``."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    mapping = topic_map or TopicMap.default()
    src, dst = Path(bag), Path(output)
    if not src.exists():
        raise BagImportError(f"bag {src} does not exist")
    report = ImportReport(dst)
    try:
        with AnyReader([src]) as reader, atomic_output(dst) as stream:
            writer = _Writer(stream, {"source": "rosbag import", "bag": src.name,
                                      "robot": "unknown (imported)"})
            wanted = []
            for conn in sorted(reader.connections, key=lambda c: (c.topic, c.msgtype)):
                rule = mapping.rules.get(conn.topic)
                if rule is None:
                    report.skipped[conn.topic] = f"{conn.msgtype}: not in the topic mapping"
                elif conn.msgtype not in CONVERTERS or not any(
                        TOPICS[rule.topic].sample_type is t
                        for t in _TARGET_TYPES[conn.msgtype]):
                    report.skipped[conn.topic] = (f"{conn.msgtype}: cannot become "
                                                  f"{rule.topic}")
                else:
                    wanted.append(conn)
            for conn, timestamp, raw in reader.messages(connections=wanted):
                rule = mapping.rules[conn.topic]
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                    sample = CONVERTERS[conn.msgtype](msg, rule, _stamp(msg, int(timestamp)))
                except (BagImportError, LogFormatError, ValueError) as err:
                    report.failed.setdefault(conn.topic, str(err))
                    continue
                writer.write(rule.topic, sample, int(timestamp))
                report.written[rule.topic] = report.written.get(rule.topic, 0) + 1
            writer.mcap.finish()
    except AnyReaderError as err:
        raise BagImportError(f"cannot read bag {src}: {err}") from err
    return report
