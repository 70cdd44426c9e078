"""robots/kejia.yaml and `kejia record --robot`: devices from the source registry, a plain
source (the simulator's kind) played at its pace beside live devices on loopback."""

from __future__ import annotations

from pathlib import Path

import pytest

from kejia.cli import main
from recorder.live.capture import CameraDevice
from recorder.live.dialogue_source import DialogueDevice
from recorder.live.events import EVENTS_TOPIC
from recorder.live.robotconfig import RobotConfigError, load_robot
from recorder.live.scip import ScipDevice
from recorder.live.scipemu import ScipEmulator
from recorder.live.sourcedevice import SourceDevice
from recorder.live.zenoh_source import ZenohDevice
from recorder.sources import SOURCES
from tests.recorder.live_helpers import sim_scans, speech_server
from tests.recorder.synthetic import SyntheticSource

ROBOT = Path(__file__).resolve().parents[2] / "robots" / "kejia.yaml"


def test_the_kejia_configuration() -> None:
    robot = load_robot(ROBOT)
    kinds = {d.name: type(d) for d in robot.devices}
    assert kinds == {"ros": ZenohDevice, "laser": ScipDevice, "camera1394": CameraDevice,
                     "dialogue": DialogueDevice}
    expected = {t: r for d in robot.devices for t, r in d.expected.items()}
    assert expected["/laser/scan"] == 40.0 and expected["/kinect/rgb"] == 30.0
    assert expected["/dialogue"] is None
    ros = next(d for d in robot.devices if isinstance(d, ZenohDevice))
    assert ros.frames["camera_rgb_optical_frame"] == "kinect_rgb"
    assert robot.recording["rgb"] == "jpeg" and robot.live.backoff_max_s == 5.0


@pytest.mark.parametrize(("text", "match"), [
    ("devices: {}", "devices is empty"),
    ("devices: {x: {type: nope}}", r"devices\.x\.type: unknown source 'nope'"),
    ("devices: {x: {type: scip, colour: red}}", r"devices\.x: unknown option colour of scip"),
    ("devices: {x: {type: scip}}\nfaults: {stall: 1}", r"faults\.stall is unknown"),
    ("devices: {x: {type: scip}}\nfaults: {stall_s: -1}", "stall_s must be a positive"),
    ("robots: 1", "unknown key robots"),
])
def test_errors_name_the_file_and_field(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(RobotConfigError, match=match) as info:
        load_robot(path)
    assert str(path) in str(info.value)


def test_record_robot_from_the_command_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(SOURCES, "synthetic", lambda seed=0: SyntheticSource(
        int(seed), kinect_hz=1.0, camera1394=False, ground_truth=False))
    turns = [b'{"speaker": "user", "text": "hello", "confidence": 0.5, "stamp": 12.5}\n']
    with ScipEmulator(sim_scans(), rate_hz=100.0) as emu, speech_server(turns) as port:
        robot = tmp_path / "robot.yaml"
        robot.write_text(f"""
robot: test-kejia
recording: {{rgb: raw, compression: lz4}}
faults: {{backoff_s: 0.02, backoff_max_s: 0.1}}
devices:
  laser: {{type: scip, host: 127.0.0.1, port: {emu.port}, rate_hz: 100}}
  speech: {{type: dialogue, port: {port}}}
  synth: {{type: synthetic, seed: 3, topics: [/tf, /kinect/calibration]}}
""")
        config = load_robot(robot)
        assert isinstance(config.devices[2], SourceDevice)
        out = tmp_path / "robot.mcap"
        code = main(["record", "--robot", str(robot), "--duration", "2.0", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "gaps: 0 (every topic complete)" in captured.out
    assert "clock laser:" in captured.out
    # in a pipe: events as lines, no status block
    assert "kejia record: laser connected" in captured.err
    assert "(expected" not in captured.err
    from replay.reader import open_recording

    with open_recording(out) as rec:
        meta = rec.metadata["recording"]
        msgs = list(rec.messages())
        skipped = dict(rec.skipped)
    assert meta["robot"] == "test-kejia" and meta["compression"] == "lz4"
    assert meta["device.laser"] == f"scip tcp://127.0.0.1:{emu.port}"
    assert skipped.get(EVENTS_TOPIC, 0) >= 3  # connected x3, not decoded by the replay
    topics = {m.topic for m in msgs}
    assert {"/tf", "/kinect/calibration"} <= topics  # the plain source's, at its pace
    assert "/kinect/rgb" not in topics  # not asked for


def test_status_lines_compare_rates() -> None:
    from recorder.live.status import LiveStatus, TopicStatus

    st = LiveStatus(2.0, 10.0, (TopicStatus("/laser/scan", "laser", 39.5, 40.0, 79, 1, 1, True),
                                TopicStatus("/dialogue", "speech", 0.0, None, 0, 0, 0, False)),
                    {"laser": 0.0123, "speech": None}, 3_500_000)
    lines = st.lines()
    assert lines[0] == "recording 2.0 / 10.0 s  3.5 MB"
    assert "39.5 Hz (expected  40.0)" in lines[1] and "1 dropped" in lines[1]
    assert lines[1].endswith("1 gap  GAP")
    assert "(expected     -)" in lines[2] and lines[2].endswith("0 gaps")
    assert lines[3] == "  clock error bound: laser 0.012 ms, speech -"


def test_a_device_topic_outside_the_table_is_refused_before_recording(tmp_path: Path) -> None:
    from recorder.errors import RecorderError
    from recorder.live.session import record_live

    out = tmp_path / "x.mcap"
    with pytest.raises(RecorderError, match="'/foo' is not a recorded topic"):
        record_live([CameraDevice("0", topic="/foo")], out, 1.0)
    assert not out.exists()
