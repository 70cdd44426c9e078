"""ROS 2 topics through Zenoh (the transport of ROS 2's ``rmw_zenoh``), as a live device.

The device opens a Zenoh session (``eclipse-zenoh``) in ``peer`` or ``client`` mode with
explicit endpoints only: multicast and gossip scouting are off, so it talks to nothing
but the endpoints configured (``connect``, ``listen``; e.g. ``tcp/127.0.0.1:7447`` for a
router on the robot's computer). For every mapped ROS topic it subscribes to
``<domain>/<topic>/**`` (the key expression ``rmw_zenoh`` publishes under:
``<domain>/<topic>/<type>/<type hash>``), or to the rule's ``key`` when given (e.g. a
``zenoh-bridge-ros2dds`` key, with the rule's ``type``). Payloads are CDR, decoded by
the ``rosbags`` serialiser with the type from the key (``sensor_msgs::msg::dds_::Image_``
-> ``sensor_msgs/msg/Image``) or the rule, and mapped to the KeJia log format by
:mod:`recorder.rosmsg`, the mapping of ``kejia import``: images, compressed images,
camera infos, laser scans, ``tf2_msgs/TFMessage`` and ``std_msgs/String`` dialogue.

The device stamp is the message's header stamp (the arrival for messages without one).
A message that cannot be decoded or mapped is rejected (counted and reported once per
topic by the session); the session is closed and reopened when it stalls.
"""

from __future__ import annotations

import contextlib
import json
import queue
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from recorder.live.device import DeviceError, Reading, Rejected
from recorder.rosmsg import RosMessageError, TopicRule, convert
from recorder.samples import Transforms
from recorder.topics import TOPICS

__all__ = ["ZenohConnection", "ZenohDevice", "ZenohRule", "open_zenoh_source", "ros_type"]


@dataclass(frozen=True, slots=True)
class ZenohRule:
    """One ROS topic: where it goes (``rule``), its expected rate, and optionally the key
    expression and ROS type when the publisher is not ``rmw_zenoh``."""

    ros_topic: str
    rule: TopicRule
    rate_hz: float | None = None
    key: str | None = None
    msgtype: str | None = None


def ros_type(key: str) -> str | None:
    """The ROS type in an ``rmw_zenoh`` key expression (``None`` when there is none):
    ``0/scan/sensor_msgs::msg::dds_::LaserScan_/RIHS01_ab..`` -> ``sensor_msgs/msg/LaserScan``."""
    for part in key.split("/"):
        if "::" in part:
            names = [p for p in part.split("::") if p != "dds_"]
            if len(names) == 3:
                return f"{names[0]}/{names[1]}/{names[2].rstrip('_')}"
    return None


class ZenohConnection:
    """An open Zenoh session with one subscriber per rule."""

    def __init__(self, device: ZenohDevice) -> None:
        import zenoh
        from rosbags.typesys import Stores, get_typestore

        self._device = device
        self._typestore = get_typestore(Stores(device.ros_distro))
        self._queue: queue.Queue[tuple[ZenohRule, str, bytes, int]] = queue.Queue(
            device.queue_messages)
        self.rejected = 0
        try:
            self._session = zenoh.open(device.zenoh_config())
        except Exception as err:  # zenoh raises its own ZError
            raise DeviceError(f"zenoh: cannot open a session ({err})") from err
        self._subs = []
        try:
            for r in device.rules:
                self._subs.append(self._session.declare_subscriber(
                    device.key_of(r), self._callback(r)))
        except Exception as err:
            self._session.close()
            raise DeviceError(f"zenoh: cannot subscribe ({err})") from err

    def _callback(self, rule: ZenohRule) -> Any:
        clock = self._device.clock

        def on_sample(sample: Any) -> None:
            arrival = clock()
            try:
                self._queue.put_nowait((rule, str(sample.key_expr),
                                        bytes(sample.payload.to_bytes()), arrival))
            except queue.Full:
                self.rejected += 1
        return on_sample

    def read(self, timeout_s: float) -> Sequence[Reading | Rejected]:
        try:
            items = [self._queue.get(timeout=timeout_s)]
        except queue.Empty:
            return ()
        while len(items) < 64:
            try:
                items.append(self._queue.get_nowait())
            except queue.Empty:
                break
        out: list[Reading | Rejected] = []
        for rule, key, payload, arrival in items:
            msgtype = rule.msgtype or ros_type(key)
            if msgtype is None:
                out.append(Rejected(rule.rule.topic, f"no ROS type in key {key!r} (give 'type')"))
                continue
            try:
                msg = self._typestore.deserialize_cdr(payload, msgtype)
                sample = convert(msgtype, msg, rule.rule, 0)
            except RosMessageError as err:
                out.append(Rejected(rule.rule.topic, f"{rule.ros_topic}: {err}"))
                continue
            except Exception as err:  # rosbags: unknown type, truncated CDR
                out.append(Rejected(rule.rule.topic, f"{rule.ros_topic}: {msgtype}: cannot decode "
                                                         f"({err})"))
                continue
            sample = _rename_frames(sample, self._device.frames)
            if sample.capture_ns == 0:  # no header stamp (std_msgs/String)
                out.append(Reading(rule.rule.topic, replace(sample, capture_ns=arrival),
                                   arrival, stamped=False))
            else:
                out.append(Reading(rule.rule.topic, sample, arrival))
        return out

    def close(self) -> None:
        for s in self._subs:
            with contextlib.suppress(Exception):  # already closed
                s.undeclare()
        self._session.close()


@dataclass(frozen=True, slots=True)
class ZenohDevice:
    """ROS 2 topics over Zenoh (see the module). ``connect_to`` and ``listen_on`` are
    Zenoh endpoints; ``domain`` the ROS domain id; ``ros_distro`` the ``rosbags`` type store."""

    rules: tuple[ZenohRule, ...]
    connect_to: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    listen_on: tuple[str, ...] = ()
    mode: str = "peer"
    domain: int = 0
    name: str = "ros"
    ros_distro: str = "ros2_jazzy"
    stall_s: float | None = None
    queue_messages: int = 1024
    frames: Mapping[str, str] = field(default_factory=dict)
    clock: Any = field(default=time.time_ns, compare=False)

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client"):
            raise DeviceError(f"zenoh mode must be peer or client, not {self.mode!r}")
        if not self.connect_to and not self.listen_on:
            raise DeviceError("zenoh needs at least one connect or listen endpoint "
                              "(scouting is off)")
        for r in self.rules:
            if r.rule.topic not in TOPICS or TOPICS[r.rule.topic].sample_type is None:
                raise DeviceError(f"zenoh topic {r.ros_topic}: {r.rule.topic!r} is not a "
                                  "recorded KeJia topic")

    @property
    def expected(self) -> Mapping[str, float | None]:
        out: dict[str, float | None] = {}
        for r in self.rules:  # several ROS topics may feed one KeJia topic
            prev = out.get(r.rule.topic)
            out[r.rule.topic] = r.rate_hz if prev is None else max(prev, r.rate_hz or 0)
        return out

    @property
    def metadata(self) -> Mapping[str, str]:
        return {f"device.{self.name}": (f"zenoh {self.mode} connect={','.join(self.connect_to)} "
                                        f"listen={','.join(self.listen_on)} "
                                        f"domain={self.domain}")}

    def key_of(self, rule: ZenohRule) -> str:
        return rule.key or f"{self.domain}/{rule.ros_topic.strip('/')}/**"

    def zenoh_config(self) -> Any:
        import zenoh

        conf = zenoh.Config()
        conf.insert_json5("mode", json.dumps(self.mode))
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("scouting/gossip/enabled", "false")
        conf.insert_json5("connect/endpoints", json.dumps(list(self.connect_to)))
        conf.insert_json5("listen/endpoints", json.dumps(list(self.listen_on)))
        return conf

    def connect(self) -> ZenohConnection:
        return ZenohConnection(self)


def _rename_frames(sample: Any, frames: Mapping[str, str]) -> Any:
    """``sample`` with its frames renamed by ``frames`` (a driver's frame names -> the
    KeJia frames, e.g. ``camera_rgb_optical_frame: kinect_rgb``)."""
    if not frames:
        return sample
    if isinstance(sample, Transforms):
        return replace(sample, transforms=tuple(
            replace(t, parent_frame_id=frames.get(t.parent_frame_id, t.parent_frame_id),
                    child_frame_id=frames.get(t.child_frame_id, t.child_frame_id))
            for t in sample.transforms))
    frame = getattr(sample, "frame_id", None)
    if isinstance(frame, str) and frame in frames:
        return replace(sample, frame_id=frames[frame])
    return sample


def _rules(topics: Any) -> tuple[ZenohRule, ...]:
    """Rules from a mapping ``ROS topic -> KeJia topic | {topic, speaker, confidence,
    rate_hz, key, type}`` (the form of ``robots/kejia.yaml`` and of ``replay/bagmap.yaml``),
    or from text ``/scan=/laser/scan,/tf=/tf``."""
    if isinstance(topics, str):
        pairs = [p.split("=", 1) for p in topics.split(",") if p.strip()]
        if any(len(p) != 2 for p in pairs):
            raise DeviceError(f"zenoh topics must be ROS=KEJIA pairs, not {topics!r}")
        topics = {a.strip(): b.strip() for a, b in pairs}
    if not isinstance(topics, Mapping) or not topics:
        raise DeviceError("zenoh needs topics: a mapping of ROS topic -> KeJia topic")
    out = []
    for ros, value in topics.items():
        if isinstance(value, str):
            out.append(ZenohRule(str(ros), TopicRule(value)))
            continue
        if not isinstance(value, Mapping) or not isinstance(value.get("topic"), str):
            raise DeviceError(f"zenoh topics.{ros} must be a KeJia topic or {{topic: ...}}")
        speaker = str(value.get("speaker", "user"))
        if speaker not in ("user", "robot"):
            raise DeviceError(f"zenoh topics.{ros}.speaker must be user or robot, not "
                              f"{speaker!r}")
        rate = value.get("rate_hz")
        out.append(ZenohRule(str(ros), TopicRule(value["topic"], speaker,
                                                 float(value.get("confidence", 1.0))),
                             None if rate is None else float(rate), value.get("key"),
                             value.get("type")))
    return tuple(out)


def _endpoints(value: Any) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, str):
        return tuple(v.strip() for v in value.split(",") if v.strip())
    return tuple(str(v) for v in value)


def open_zenoh_source(topics: Any = "/scan=/laser/scan,/tf=/tf",
                      connect: Any = "tcp/127.0.0.1:7447", listen: Any = None,
                      mode: str = "peer", domain: int | str = 0, name: str = "ros",
                      ros_distro: str = "ros2_jazzy", frames: Any = None,
                      stall_s: float | str | None = None) -> ZenohDevice:
    """ROS 2 topics over Zenoh (rmw_zenoh): ``topics`` maps ROS topics to KeJia topics
    (as in kejia import's mapping), connect/listen are Zenoh endpoints (scouting is off),
    frames renames the drivers' frames to KeJia's; CDR decoded with rosbags (a live
    device: record with kejia record --robot)."""
    if isinstance(frames, str):
        frames = dict(p.split("=", 1) for p in frames.split(",") if "=" in p)
    return ZenohDevice(_rules(topics), _endpoints(connect), _endpoints(listen), mode,
                       int(domain), name, ros_distro,
                       None if stall_s is None else float(stall_s),
                       frames={str(k): str(v) for k, v in (frames or {}).items()})
