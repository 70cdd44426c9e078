"""The Foxglove server on loopback: a WebSocket client receives the advertised channels and
the sample's messages (recorded and derived), and the server stops cleanly."""

from __future__ import annotations

import asyncio
import base64
import io
import json
import struct
import threading
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest
import websockets
from mcap.reader import make_reader

from replay.engine import ReplayConfig
from replay.foxglove_server import CLOUD_TOPIC, FoxgloveError, FoxgloveReplay
from replay.player import Window
from replay.run import replay_recording
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"
END_S = 0.5  # the window served: the first KB and the first user turn are in it
SUBPROTOCOL = "foxglove.sdk.v1"


def _window_counts(start_ns: int, end_ns: int) -> Counter[str]:
    counts: Counter[str] = Counter()
    with open(SAMPLE, "rb") as f:
        for _s, channel, message in make_reader(f).iter_messages():
            if start_ns <= message.log_time < end_ns:
                counts[channel.topic] += 1
    return counts


async def _client(port: int, want: int, ready: threading.Event) -> dict[str, Any]:
    """Connect, subscribe to every advertised channel, receive ``want`` messages (then
    set ``ready``) and wait for the server to close the connection."""
    got: dict[str, Any] = {"messages": [], "closed": False}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                  max_size=None) as ws:
        got["info"] = json.loads(await ws.recv())
        adv = json.loads(await ws.recv())
        assert adv["op"] == "advertise"
        got["channels"] = channels = {c["id"]: c for c in adv["channels"]}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": cid, "channelId": cid} for cid in channels]}))
        while len(got["messages"]) < want:
            m = await asyncio.wait_for(ws.recv(), 20)
            if isinstance(m, bytes) and m[0] == 1:  # message data: subscription, time, bytes
                sid, log_ns = struct.unpack_from("<IQ", m, 1)
                got["messages"].append((channels[sid]["topic"], log_ns, m[13:]))
        ready.set()
        try:  # the server closes the connection when it stops
            while True:
                await asyncio.wait_for(ws.recv(), 20)
        except websockets.ConnectionClosed:
            got["closed"] = True
    return got


@pytest.fixture(scope="module")
def derived() -> tuple[dict[str, list[tuple[int, bytes]]], dict[str, bytes], int]:
    """The derived MCAP of the same window: messages and schemas per topic, start time."""
    run = replay_recording([SAMPLE], ReplayConfig(window=Window(None, END_S)))
    per_topic: dict[str, list[tuple[int, bytes]]] = {}
    schemas: dict[str, bytes] = {}
    for schema, channel, message in make_reader(io.BytesIO(run.derived)).iter_messages():
        per_topic.setdefault(channel.topic, []).append((message.log_time, message.data))
        schemas[channel.topic] = schema.data
    assert run.result.start_ns is not None
    return per_topic, schemas, run.result.start_ns


def test_a_client_gets_the_channels_and_messages_and_the_server_stops(
        derived: tuple[dict[str, list[tuple[int, bytes]]], dict[str, bytes], int]) -> None:
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    per_topic, schemas, start_ns = derived
    end_ns = start_ns + round(END_S * 1e9)
    recorded = _window_counts(start_ns, end_ns)
    want = sum(recorded.values()) + sum(len(v) for v in per_topic.values()) + recorded[
        "/kinect/depth"]  # one cloud per depth image
    fx = FoxgloveReplay([SAMPLE], ReplayConfig(window=Window(None, END_S)), port=0, rate=0)
    with fx, ThreadPoolExecutor(1) as pool:
        port = fx.port
        ready = threading.Event()
        client = pool.submit(asyncio.run, _client(port, want, ready))
        served = fx.play(subscriptions=len(fx.topics), settle_s=0)
        ready.wait(30)  # the client has read everything (or failed) before the stop
        fx.stop()
        got = client.result(timeout=30)
    assert got["closed"] and not served.stopped
    assert got["info"]["op"] == "serverInfo" and "time" in got["info"]["capabilities"]
    channels = {c["topic"]: c for c in got["channels"].values()}
    for topic in (*recorded, *per_topic, "/plan", "/kb/scene", CLOUD_TOPIC):
        assert topic in channels, topic
    assert channels["/kb/scene"]["schemaName"] == "foxglove.SceneUpdate"
    assert channels["/tf"]["schemaName"] == "foxglove.FrameTransforms"
    for topic, data in schemas.items():  # the derived MCAP's schemas, unchanged
        assert base64.b64decode(channels[topic]["schema"]) == data, topic
    messages = got["messages"]
    counts = Counter(t for t, _, _ in messages)
    assert counts == served.counts
    for topic, n in recorded.items():
        assert counts[topic] == n, topic
    for topic, items in per_topic.items():  # same bytes at the same log times
        assert [(ns, data) for t, ns, data in messages if t == topic] == items, topic
    assert {"/kb", "/kb/scene", "/parse", "/grounding", "/dialogue/robot"} <= set(per_topic)
    times = [ns for _, ns, _ in messages]
    assert times == sorted(times) and start_ns <= times[0] and times[-1] < end_ns
    scene = SceneUpdate.FromString(next(d for t, _, d in messages if t == "/kb/scene"))
    assert len(scene.entities) == 8 and all(e.cubes for e in scene.entities)
    cloud = PointCloud.FromString(next(d for t, _, d in messages if t == CLOUD_TOPIC))
    pts = np.frombuffer(cloud.data, "<f4").reshape(-1, 3)
    assert cloud.frame_id == "kinect_rgb" and len(pts) > 1000
    assert 0.3 < float(np.median(pts[:, 2])) < 5.0  # metres in front of the camera
    with pytest.raises(OSError):  # nothing listens any more
        asyncio.run(websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                       open_timeout=5).__aenter__())


def test_pacing_follows_the_log_times_at_the_rate() -> None:
    now = [0.0]
    waits: list[float] = []

    def sleep(s: float) -> bool:
        waits.append(s)
        now[0] += s
        return False

    cfg = ReplayConfig(window=Window(None, END_S))
    with FoxgloveReplay([SAMPLE], cfg, port=0, rate=2.0, clock=lambda: now[0]) as fx:
        served = fx.play(wait=False, sleep=sleep)
    assert served.total > 0 and not served.stopped
    # the last message of the window is at 0.4 s: 0.2 s at twice real time
    assert sum(waits) == pytest.approx(0.2, abs=1e-6)
    assert all(w > 0 for w in waits)


def test_a_stop_while_waiting_for_a_client_returns_at_once() -> None:
    stop = threading.Event()
    with FoxgloveReplay([SAMPLE], ReplayConfig(window=Window(None, END_S)), port=0) as fx:
        threading.Timer(0.2, stop.set).start()
        served = fx.play(stop)
    assert served.stopped and served.total == 0


def test_bad_rate_and_busy_port_are_errors() -> None:
    with pytest.raises(FoxgloveError, match="--rate"):
        FoxgloveReplay([SAMPLE], rate=-1)
    cfg = ReplayConfig(window=Window(None, END_S))
    with FoxgloveReplay([SAMPLE], cfg, port=0) as fx, pytest.raises(FoxgloveError,
                                                                     match="cannot serve"):
        FoxgloveReplay([SAMPLE], cfg, port=fx.port).start()
