"""A replay served live to the Foxglove app over the Foxglove WebSocket protocol.

:class:`FoxgloveReplay` runs the replay first (:func:`replay.run.replay_recording`, its
outputs kept as the derived MCAP's messages: :func:`replay.messages.output_messages`, the
same schemas and encodings as :class:`replay.sinks.DerivedMcapSink`), then serves, with
``foxglove-sdk``'s WebSocket server, in log-time order and paced at ``rate`` times real
time:

- every recorded message as recorded (its bytes, channel and schema: ``/tf``
  ``foxglove.FrameTransforms``, ``/kinect/rgb`` ``foxglove.CompressedImage``,
  ``/laser/scan`` ``foxglove.LaserScan``, ``/dialogue`` ``kejia.DialogueTurn``, ...);
- the derived topics of :data:`replay.messages.DERIVED_TOPICS` (``/kb``, ``/kb/scene``
  as ``foxglove.SceneUpdate``, ``/parse``, ``/grounding``, ``/plan``,
  ``/dialogue/robot``, ``/replay/log``), each at its input's log time;
- ``/kinect/cloud``: each Kinect depth image as a ``foxglove.PointCloud`` in its optical
  frame (every :data:`CLOUD_STEP`-th pixel both ways, metres), so that the 3D panel shows
  the scene.

Every message keeps its recorded log time and the server's time (``Capability.Time``)
follows it. The server binds 127.0.0.1 unless told otherwise. It waits for a client to
subscribe (:meth:`FoxgloveReplay.play`) and stops when the replay has been served or the
stop event is set; ``docs/viewing.md`` describes the layout shipped for it.
"""

from __future__ import annotations

import heapq
import os
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
from foxglove.websocket import Capability, ServerListener
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.schema import build_file_descriptor_set

from recorder.errors import RecorderError
from recorder.logformat import decode, parse_message, to_timestamp
from recorder.reading import read_messages
from recorder.samples import CameraInfo, DepthImage
from recorder.scan import file_buffer
from recorder.topics import KINECT_CALIBRATION, KINECT_DEPTH
from replay.engine import ReplayConfig
from replay.errors import ReplayError
from replay.messages import DERIVED_TOPICS, output_messages
from replay.outputs import Output
from replay.run import replay_recording

__all__ = [
    "CLOUD_STEP",
    "CLOUD_TOPIC",
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "FoxgloveError",
    "FoxgloveReplay",
    "Served",
    "depth_cloud",
]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
"""Foxglove's usual WebSocket port."""
CLOUD_TOPIC = "/kinect/cloud"
CLOUD_STEP = 4
"""Every this-many-th depth pixel (both ways) goes into ``/kinect/cloud`` (count; 4:
~19,000 points at 640x480)."""
_SETTLE_S = 0.5
"""After the first subscription, how long to wait for a client's other subscriptions
(seconds; the app subscribes panel by panel)."""


class FoxgloveError(ReplayError):
    """The Foxglove server cannot start (a port in use, a bad address, a bad rate)."""


@dataclass(frozen=True, slots=True)
class _Item:
    log_ns: int
    order: int  # 0 recorded, 1 derived: at equal log times the input comes first
    topic: str
    data: bytes
    schema: Any = None
    encoding: str = "protobuf"


@dataclass(slots=True)
class Served:
    """What :meth:`FoxgloveReplay.play` published: messages per topic, and whether it
    was stopped before the end."""

    counts: dict[str, int] = field(default_factory=dict)
    stopped: bool = False

    @property
    def total(self) -> int:
        return sum(self.counts.values())


def depth_cloud(depth: DepthImage, k: Sequence[float], log_ns: int,
                step: int = CLOUD_STEP) -> Any:
    """The depth image (millimetres, 0 = missing) as a ``foxglove.PointCloud`` of ``x y
    z`` float32 metres in its optical frame, every ``step``-th pixel both ways."""
    d = depth.data[::step, ::step].astype(np.float32) / 1000.0
    v, u = np.mgrid[0:depth.data.shape[0]:step, 0:depth.data.shape[1]:step]
    ok = d > 0
    z = d[ok]
    fx, cx, fy, cy = k[0], k[2], k[4], k[5]
    pts = np.stack([(u[ok] - cx) * z / fx, (v[ok] - cy) * z / fy, z], axis=1)
    msg: Any = PointCloud(timestamp=to_timestamp(log_ns), frame_id=depth.frame_id,
                          point_stride=12, data=pts.astype("<f4").tobytes())
    msg.pose.orientation.w = 1.0
    for i, name in enumerate("xyz"):
        msg.fields.add(name=name, offset=4 * i, type=PackedElementField.FLOAT32)
    return msg


def _proto_schema(cls: Any) -> tuple[str, str, bytes, str]:
    """(schema name, schema encoding, schema data, message encoding) of a protobuf class,
    built as :class:`replay.sinks.DerivedMcapSink` builds it."""
    return (cls.DESCRIPTOR.full_name, "protobuf",
            build_file_descriptor_set(cls).SerializeToString(deterministic=True), "protobuf")


class _Collector:
    """A replay sink keeping the outputs as derived messages."""

    def __init__(self) -> None:
        self.items: list[_Item] = []

    def write(self, output: Output) -> None:
        for topic, msg in output_messages(output):
            self.items.append(_Item(output.log_ns, 1, topic,
                                    msg.SerializeToString(deterministic=True)))

    def close(self, context: Any) -> bytes:
        return b""


class _Listener(ServerListener):
    """Counts subscriptions (``foxglove.websocket.ServerListener``)."""

    def __init__(self) -> None:
        self.subscriptions = 0
        self.last = 0.0

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.subscriptions += 1
        self.last = time.monotonic()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self.subscriptions = max(0, self.subscriptions - 1)


class FoxgloveReplay:
    """The replay of ``paths`` served on ``host:port`` (``port`` 0: the OS chooses; see
    :attr:`port`). ``rate`` is the factor of real time (0: as fast as the server takes
    the messages; a slow client then misses some). ``cloud`` adds ``/kinect/cloud``;
    ``clock`` (seconds) paces.

    Use as a context manager (the server stops on exit), then :meth:`play`.
    """

    def __init__(self, paths: Sequence[str | os.PathLike[str]],
                 config: ReplayConfig | None = None, *, host: str = DEFAULT_HOST,
                 port: int = DEFAULT_PORT, rate: float = 1.0, cloud: bool = True,
                 tick: Callable[[int], None] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not (rate == 0 or 0 < rate <= 1e6):
            raise FoxgloveError(f"--rate must be 0 (as fast as possible) or a factor > 0 "
                                f"of real time up to 1e6, not {rate}")
        if not 0 <= port <= 65535:
            raise FoxgloveError(f"--port must be in 0..65535, not {port}")
        self.paths = [Path(p) for p in paths]
        self.config = config or ReplayConfig()
        self.host, self.rate, self.cloud = host, rate, cloud
        self._port = port
        self._tick = tick
        self._clock = clock
        self._server: Any = None
        self._channels: dict[str, Any] = {}
        self._derived: list[_Item] = []
        self._listener = _Listener()
        self._context: Any = None
        self._bounds: tuple[int | None, int | None] = (None, None)

    # ------------------------------------------------------------------ set-up
    def __enter__(self) -> FoxgloveReplay:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def port(self) -> int:
        """The port the server listens on."""
        if self._server is None:
            raise FoxgloveError("the Foxglove server is not running")
        return int(self._server.port)

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> schema name of the advertised channels."""
        return {t: str(c.schema_name()) for t, c in sorted(self._channels.items())}

    def start(self) -> None:
        """Replay the recording (the derived messages), then start the server with a
        channel per recorded and derived topic."""
        collector = _Collector()
        run = replay_recording(self.paths, self.config, sinks=(collector,), tick=self._tick)
        self._derived = collector.items
        start = run.result.start_ns
        window = self.config.window
        self._bounds = (
            None if start is None or window.start_s is None else start + round(
                window.start_s * 1e9),
            None if start is None or window.end_s is None else start + round(
                window.end_s * 1e9))
        context = foxglove.Context()
        self._context = context
        for topic, spec in self._recorded_channels().items():
            self._channel(topic, *spec)
        for topic, cls in DERIVED_TOPICS.items():
            self._channel(topic, *_proto_schema(cls))
        if self.cloud:
            self._channel(CLOUD_TOPIC, *_proto_schema(PointCloud))
        try:
            self._server = foxglove.start_server(
                name="kejia replay", host=self.host, port=self._port, context=context,
                capabilities=[Capability.Time], server_listener=self._listener)
        except Exception as err:  # the SDK raises RuntimeError and friends
            raise FoxgloveError(f"cannot serve on {self.host}:{self._port}: {err}") from err

    def _channel(self, topic: str, name: str, encoding: str, data: bytes,
                 message_encoding: str) -> None:
        if topic in self._channels:
            return
        schema = foxglove.Schema(name=name, encoding=encoding, data=bytes(data))
        self._channels[topic] = foxglove.Channel(topic, schema=schema,
                                                 message_encoding=message_encoding,
                                                 context=self._context)

    def _recorded_channels(self) -> dict[str, tuple[str, str, bytes, str]]:
        """Topic -> (schema name, schema encoding, schema data, message encoding) from
        the files' summaries (a file without one: its channels are added when met)."""
        out: dict[str, tuple[str, str, bytes, str]] = {}
        for path in self.paths:
            try:
                with open(path, "rb") as f:
                    summary = make_reader(f).get_summary()
            except (McapError, OSError, ValueError, EOFError):  # channels come when met
                continue
            if summary is None:
                continue
            for channel in summary.channels.values():
                schema = summary.schemas.get(channel.schema_id)
                if schema is not None:
                    out.setdefault(channel.topic, (schema.name, schema.encoding, schema.data,
                                                   channel.message_encoding))
        return dict(sorted(out.items()))

    def stop(self, drain_s: float = 0.0) -> None:
        """Stop the server (idempotent), after ``drain_s`` seconds in which the messages
        still queued for the clients are sent."""
        if self._server is not None:
            if drain_s > 0:
                time.sleep(drain_s)
            self._server.stop()
            self._server = None

    # ------------------------------------------------------------------ serving
    def _recorded(self) -> Iterator[_Item]:
        lo, hi = self._bounds
        per_file = [self._file_items(p, lo, hi) for p in self.paths]
        yield from heapq.merge(*per_file, key=lambda i: (i.log_ns, i.order, i.topic))

    @staticmethod
    def _file_items(path: Path, lo: int | None, hi: int | None) -> Iterator[_Item]:
        with open(path, "rb") as f:
            for schema, channel, message in read_messages(file_buffer(f), path):
                if (lo is not None and message.log_time < lo) or (
                        hi is not None and message.log_time >= hi):
                    continue
                yield _Item(message.log_time, 0, channel.topic, bytes(message.data),
                            schema, channel.message_encoding)

    def wait_for_client(self, stop: threading.Event, subscriptions: int = 1,
                        settle_s: float = _SETTLE_S) -> bool:
        """Wait until clients hold ``subscriptions`` subscriptions and none came for
        ``settle_s`` seconds; ``False`` when ``stop`` was set first."""
        while not stop.is_set():
            if (self._listener.subscriptions >= subscriptions
                    and time.monotonic() - self._listener.last >= settle_s):
                return True
            stop.wait(0.02)
        return False

    def play(self, stop: threading.Event | None = None, *, wait: bool = True,
             subscriptions: int = 1, settle_s: float = _SETTLE_S,
             sleep: Callable[[float], bool] | None = None) -> Served:
        """Serve the recording and the derived messages in log-time order (see the module
        docstring); ``wait`` first waits for a client (:meth:`wait_for_client`). Returns
        when everything was served or ``stop`` was set. ``sleep`` waits the pacing's
        seconds (default: on ``stop``; returns ``True`` when stopped)."""
        stop = stop or threading.Event()
        sleep = sleep or stop.wait
        served = Served()
        if self._server is None:
            raise FoxgloveError("the Foxglove server is not running (use start())")
        if wait and not self.wait_for_client(stop, subscriptions, settle_s):
            served.stopped = True
            return served
        derived = iter(sorted(self._derived, key=lambda i: (i.log_ns, i.order, i.topic)))
        origin: tuple[float, int] | None = None
        calibration: CameraInfo | None = None
        for item in heapq.merge(self._recorded(), derived,
                                key=lambda i: (i.log_ns, i.order, i.topic)):
            if stop.is_set():
                served.stopped = True
                break
            if self.rate > 0:
                if origin is None:
                    origin = (self._clock(), item.log_ns)
                due = origin[0] + (item.log_ns - origin[1]) / 1e9 / self.rate
                delay = due - self._clock()
                if delay > 0 and sleep(delay):
                    served.stopped = True
                    break
            self._server.broadcast_time(item.log_ns)
            self._publish(item, served)
            if item.order == 0 and item.topic in (KINECT_CALIBRATION, KINECT_DEPTH):
                calibration = self._cloud(item, calibration, served)
            if self._tick is not None:
                self._tick(1)
        return served

    def _publish(self, item: _Item, served: Served) -> None:
        channel = self._channels.get(item.topic)
        if channel is None:  # a file without a summary: its channel when first met
            if item.schema is None:
                return
            self._channel(item.topic, item.schema.name, item.schema.encoding,
                          item.schema.data, item.encoding)
            channel = self._channels[item.topic]
        channel.log(item.data, log_time=item.log_ns)
        served.counts[item.topic] = served.counts.get(item.topic, 0) + 1

    def _cloud(self, item: _Item, calibration: CameraInfo | None, served: Served
               ) -> CameraInfo | None:
        """Keep the Kinect calibration; publish each depth image's cloud with it."""
        if item.schema is None:
            return calibration
        try:
            sample = decode(parse_message(item.schema.name, item.data), {})
        except RecorderError:  # an undecodable image: no cloud (the image is served)
            return calibration
        if isinstance(sample, CameraInfo):
            return sample
        if self.cloud and isinstance(sample, DepthImage) and calibration is not None:
            msg = depth_cloud(sample, calibration.k, item.log_ns)
            self._publish(_Item(item.log_ns, 1, CLOUD_TOPIC,
                                msg.SerializeToString(deterministic=True)), served)
        return calibration
