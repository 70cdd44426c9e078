"""The Hokuyo SCIP 2.0 client against an emulator on loopback serving the simulator's
scans: decoding, garbled lines, and the emulator killed mid-recording."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from recorder.check import check_file
from recorder.live.device import DeviceError
from recorder.live.dialogue_source import DialogueDevice
from recorder.live.events import EVENTS_TOPIC, event_from_message
from recorder.live.scip import ScipDevice, decode_number, encode_number
from recorder.live.scipemu import ScipEmulator
from recorder.live.session import LiveOptions, record_live
from recorder.options import RecorderOptions
from tests.recorder.live_helpers import Events, sim_scans, speech_server

FAST = LiveOptions(backoff_s=0.02, backoff_max_s=0.1, status_every_s=0.02)


def test_numbers_round_trip() -> None:
    for v in (0, 1, 63, 64, 4095, 262143):
        assert decode_number(encode_number(v, 3)) == v


def test_scans_decoded_as_the_simulator_made_them() -> None:
    scans = sim_scans()[:3]
    with ScipEmulator(scans, rate_hz=200.0, garble_every=2) as emu:
        conn = ScipDevice("127.0.0.1", emu.port).connect()
        got = []
        while len(got) < 4:
            got += conn.read(1.0)
        conn.close()
    assert conn.garbled >= 3  # every second scan had a byte changed: skipped, counted
    s, ref = got[0].sample, scans[0]
    assert s.ranges.shape == ref.ranges.shape and s.frame_id == "laser"
    assert s.angle_min == pytest.approx(ref.angle_min)
    assert s.angle_increment == pytest.approx(ref.angle_increment)
    finite = np.isfinite(ref.ranges) & (ref.ranges > 0.023)
    assert np.array_equal(np.isfinite(s.ranges), finite)
    assert np.abs(s.ranges[finite] - ref.ranges[finite]).max() <= 0.0005  # mm resolution
    stamps = [r.sample.capture_ns for r in got]
    assert stamps == sorted(stamps)


def test_refused_connection_is_a_device_error() -> None:
    with ScipEmulator(sim_scans()[:1]) as emu:
        port = emu.port
    with pytest.raises(DeviceError, match=str(port)):
        ScipDevice("127.0.0.1", port).connect()


def test_emulator_killed_mid_recording(tmp_path: Path) -> None:
    out = tmp_path / "live.mcap"
    events = Events()
    stop = threading.Event()
    turns = [b'{"speaker": "user", "text": "give me the ice tea", "confidence": 0.8}\n',
             b'not a turn\n', b'{"speaker": "robot", "text": "which one?"}\n']
    with ScipEmulator(sim_scans(), rate_hz=100.0, garble_every=7) as emu, \
            speech_server(turns) as speech_port:
        devices = [ScipDevice("127.0.0.1", emu.port), DialogueDevice(port=speech_port)]
        result: list = []
        th = threading.Thread(target=lambda: result.append(record_live(
            devices, out, options=RecorderOptions(), live=FAST, stop=stop, on_event=events,
            on_status=events.on_status)))
        th.start()
        try:
            events.wait(lambda e: e.received("/laser/scan") >= 5, "scans")
            emu.kill()
            events.wait(lambda e: e.has("gap_start", "/laser/scan"), "the gap")
            before = events.received("/laser/scan")
            emu.start()  # the same port
            events.wait(lambda e: e.has("gap_end", "/laser/scan"), "the end of the gap")
            events.wait(lambda e: e.received("/laser/scan") >= before + 5, "scans again")
            events.wait(lambda e: e.received("/dialogue") >= 2, "dialogue")
        finally:
            stop.set()
            th.join()
    res = result[0]
    assert [e.kind for e in res.gaps["/laser/scan"]] == ["gap_end"]
    assert "/dialogue" not in res.gaps  # the other device was never disturbed
    assert res.rejected == {"/dialogue": 1}  # the bad line, reported and passed over
    assert res.stats.written["/dialogue"] == 2
    assert check_file(out).ok
    from replay.reader import open_recording

    with open_recording(out) as rec:
        msgs = list(rec.messages())
        assert rec.metadata["recorder_stats"]["gaps:/laser/scan"] == "1"
    laser = [m for m in msgs if m.topic == "/laser/scan"]
    assert [m.sequence for m in laser] == list(range(len(laser)))
    gap = res.gaps["/laser/scan"][0]
    assert any(m.log_ns <= gap.since_ns for m in laser)
    assert any(m.log_ns >= gap.until_ns for m in laser)
    caps = [m.publish_ns for m in laser]
    assert caps == sorted(caps)
    turns_read = [m.sample for m in msgs if m.topic == "/dialogue"]
    assert [(t.speaker, t.text, t.confidence) for t in turns_read] == [
        ("user", "give me the ice tea", 0.8), ("robot", "which one?", 1.0)]
    from recorder.reading import read_messages
    from recorder.scan import file_buffer

    with out.open("rb") as f:
        kinds = [event_from_message(_parse(m.data)).kind for _, c, m in
                 read_messages(file_buffer(f), out, topics=[EVENTS_TOPIC])]
    assert "gap_start" in kinds and "gap_end" in kinds and "disconnected" in kinds


def _parse(data: bytes):
    from recorder.proto.kejia import live_pb2

    msg = live_pb2.RecorderEvent()
    msg.ParseFromString(data)
    return msg


def test_stall_and_clock_jump_are_events(tmp_path: Path) -> None:
    out = tmp_path / "stall.mcap"
    events = Events()
    stop = threading.Event()
    # jumps are looked for once an estimate spans clock_young_s of device time
    live = LiveOptions(stall_s=0.3, backoff_s=0.02, backoff_max_s=0.1, status_every_s=0.02,
                       clock_young_s=0.1)
    with ScipEmulator(sim_scans()[:4], rate_hz=100.0) as emu:
        result: list = []
        th = threading.Thread(target=lambda: result.append(record_live(
            [ScipDevice("127.0.0.1", emu.port)], out, live=live, stop=stop, on_event=events,
            on_status=events.on_status)))
        th.start()
        try:
            events.wait(lambda e: e.received("/laser/scan") >= 60, "scans")  # 2+ bins
            emu.offset_s += 5.0  # the scanner's clock steps 5 s forward
            events.wait(lambda e: e.has("clock_jump", source="laser"), "the jump")
            emu.stall()  # the connection stays open, no more scans: reconnected
            events.wait(lambda e: e.has("connected", source="laser") >= 2, "a reconnection")
            events.wait(lambda e: e.has("gap_end", "/laser/scan"), "scans again")
        finally:
            stop.set()
            th.join()
    res = result[0]
    jump = next(e for e in res.events if e.kind == "clock_jump")
    assert abs(jump.step_ns - 5e9) < 0.1e9
    assert any("stalled" in e.reason for e in res.gaps["/laser/scan"])
    assert res.clocks["laser"].jumps == 1
    with open_recording_of(out) as rec:
        caps = [m.publish_ns for m in rec.messages(["/laser/scan"])]
        assert rec.metadata["recorder_stats"]["clock:laser"].startswith("offset_ns=")
    assert caps == sorted(caps)
    assert max(np.diff(caps)) < 2e9  # the jump did not move the capture times


def open_recording_of(path: Path):
    from replay.reader import open_recording

    return open_recording(path)
