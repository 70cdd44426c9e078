"""The ROS 2 source over Zenoh: CDR published from a Zenoh peer on 127.0.0.1 in the
test (scouting off), recorded live, read back with the replay's reader and synchroniser
like the simulated recording it was taken from."""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from recorder.live.session import LiveOptions, record_live
from recorder.live.zenoh_source import open_zenoh_source, ros_type
from recorder.logformat import CodecOptions
from recorder.options import RecorderOptions
from replay.reader import open_recording
from replay.sync import Synchroniser
from tests.recorder.live_helpers import SAMPLE, TIMEOUT_S, Events
from tests.recorder.ros2_publish import ROS_TOPICS, cdr, free_port, key, peer_config

zenoh = pytest.importorskip("zenoh")

TOPICS = ("/kinect/rgb", "/kinect/depth", "/kinect/calibration", "/laser/scan", "/tf",
          "/dialogue")
SPAN_NS = 600_000_000  # the first 0.6 s of the sample recording (3 Kinect frames)


def test_ros_type_from_rmw_zenoh_keys() -> None:
    assert ros_type(key("/scan", "sensor_msgs/msg/LaserScan")) == "sensor_msgs/msg/LaserScan"
    assert ros_type("0/tf/tf2_msgs::msg::dds_::TFMessage_/RIHS01_x") == "tf2_msgs/msg/TFMessage"
    assert ros_type("scan") is None


def _sim() -> tuple[list, dict]:
    with open_recording(SAMPLE) as rec:
        msgs = list(rec.messages(TOPICS))
        meta = dict(rec.metadata["recording"])
    t0 = msgs[0].publish_ns
    return [m for m in msgs if m.publish_ns < t0 + SPAN_NS or m.topic == "/dialogue"], meta


class _Driver:
    """The robot's drivers: stamp with their own clock (3.7 s behind the recording
    clock) at capture, publish at the sensors' pace."""

    def __init__(self, session: object) -> None:
        self.session = session
        self.dev0 = time.time_ns() - 3_700_000_000
        self.mono0 = time.monotonic_ns()
        self.pubs: dict = {}

    def now(self) -> int:
        return self.dev0 + time.monotonic_ns() - self.mono0

    def put(self, ros: str, sample: object) -> None:
        msgtype, data = cdr(sample)
        k = key(ros, msgtype)
        if k not in self.pubs:
            self.pubs[k] = self.session.declare_publisher(  # type: ignore[attr-defined]
                k, congestion_control=zenoh.CongestionControl.BLOCK)
        self.pubs[k].put(data)

    def play(self, msgs: list) -> None:
        first = msgs[0].publish_ns
        start = self.now()
        for m in msgs:
            ros = ROS_TOPICS.get(m.topic) or (
                "/speech/recognized" if m.sample.speaker == "user" else "/speech/say")
            stamp = start + (m.publish_ns - first)
            if m.topic != "/dialogue":
                time.sleep(max(0.0, (stamp - self.now()) / 1e9))
            self.put(ros, replace(m.sample, capture_ns=stamp))


def test_zenoh_recording_replays_like_the_simulated_one(tmp_path: Path) -> None:
    sim, meta = _sim()
    port = free_port()
    mapping = {ros: kejia for kejia, ros in ROS_TOPICS.items()}
    mapping["/speech/recognized"] = {"topic": "/dialogue", "speaker": "user",
                                     "confidence": 0.9}
    mapping["/speech/say"] = {"topic": "/dialogue", "speaker": "robot"}
    device = open_zenoh_source(mapping, connect=f"tcp/127.0.0.1:{port}")
    # the same codecs as the simulated recording, so the schemas compare
    codecs = CodecOptions(rgb=meta["rgb_codec"], depth=meta["depth_codec"])
    out = tmp_path / "zenoh.mcap"
    events, stop = Events(), threading.Event()
    warm = [m for m in sim if m.topic == "/tf"][:1]
    # the robot's peer listens; the recorder connects to it
    result: list = []
    rec_thread = threading.Thread(target=lambda: result.append(record_live(
        [device], out, options=RecorderOptions(codecs=codecs), stop=stop,
        live=LiveOptions(backoff_s=0.02, backoff_max_s=0.1, status_every_s=0.02),
        on_event=events, on_status=events.on_status)))
    robot = zenoh.open(peer_config([f"tcp/127.0.0.1:{port}"]))
    try:
        rec_thread.start()
        # until the recorder's subscription has reached the peer, puts are lost: send a
        # transform until one lands, then the data
        driver = _Driver(robot)
        deadline = time.monotonic() + TIMEOUT_S
        while events.received("/tf") == 0 and time.monotonic() < deadline:
            driver.put("/tf", replace(warm[0].sample, capture_ns=driver.now()))
            time.sleep(0.02)
        assert events.received("/tf") > 0, [e.line() for e in events.items]
        warmed = events.received("/tf")
        driver.play(sim)
        expected = {t: sum(m.topic == t for m in sim) for t in TOPICS}
        expected["/tf"] += warmed
        events.wait(lambda e: all(e.received(t) >= expected[t] for t in TOPICS),
                    "every message")
    finally:
        stop.set()
        rec_thread.join()
        robot.close()
    res = result[0]
    assert not res.rejected, res.rejected
    assert not res.gaps, [e.line() for e in res.events]
    with open_recording(out) as live_rec, open_recording(SAMPLE) as sim_rec:
        live = [m for m in live_rec.messages() if m.topic in TOPICS]
        simmsgs = [m for m in sim_rec.messages(TOPICS)]
    schemas = {(m.topic, m.schema) for m in live}
    assert schemas == {(m.topic, m.schema) for m in simmsgs}
    frames = {(m.topic, getattr(m.sample, "frame_id", "")) for m in live}
    assert frames == {(m.topic, getattr(m.sample, "frame_id", "")) for m in simmsgs}
    # the replay's synchroniser pairs the live recording as it pairs the simulated one
    live_frames = _sync(live)
    sim_frames = _sync([m for m in sim])
    assert len(live_frames) == len(sim_frames) >= 3
    for a, b in zip(live_frames, sim_frames, strict=True):
        assert np.array_equal(a.depth.data, b.depth.data)
        diff = np.abs(a.rgb.data.astype(int) - b.rgb.data.astype(int)).mean()
        assert diff < 3.0  # JPEG again
        assert a.kinect_info is not None and b.kinect_info is not None
        assert a.kinect_info.k == b.kinect_info.k
        assert a.transforms is not None and b.transforms is not None
        assert a.transforms.transforms == b.transforms.transforms
        a.bundle()  # perception's input
    laser = [m.sample for m in live if m.topic == "/laser/scan"]
    sim_laser = [m.sample for m in sim if m.topic == "/laser/scan"]
    assert all(np.array_equal(x.ranges, y.ranges) for x, y in zip(laser, sim_laser,
                                                                   strict=False))
    # two ROS topics (user, robot): their order across topics is the arrival order
    turns = sorted((m.sample.speaker, m.sample.text) for m in live if m.topic == "/dialogue")
    assert turns == sorted((m.sample.speaker, m.sample.text) for m in sim
                           if m.topic == "/dialogue")
    # capture times on the recording clock: increasing per topic, never after arrival
    # (their accuracy is the clock tests'; 0.6 s is all warm-up)
    for topic in TOPICS:
        caps = [m.publish_ns for m in live if m.topic == topic]
        assert caps == sorted(caps), topic
    assert all(m.publish_ns <= m.log_ns for m in live)


def _sync(msgs: list) -> list:
    s = Synchroniser()
    out = []
    for m in sorted(msgs, key=lambda m: m.sort_key):
        out += s.feed(m)
    return out + list(s.finish())
