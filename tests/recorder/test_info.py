"""``kejia info``: own recordings, files of other tools (unknown schemas), damaged files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.writer import CompressionType, Writer

from kejia.cli import main
from recorder import topics as T
from recorder.info import InfoError, format_info, read_info
from recorder.recording import record
from recorder.writer import FixedLatency, RecorderOptions

from . import synthetic as S


def _foreign_file(path: Path) -> None:
    """A file of another tool: a JSON channel, an unknown protobuf-ish schema, no schema."""
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4)
        w.start(profile="x-acme", library="acme-logger 2.0")
        js = w.register_schema("acme.Odometry", "jsonschema", b'{"type": "object"}')
        blob = w.register_schema("acme.Blob", "flatbuffer", b"\x00\x01")
        odom = w.register_channel("/odom", "json", js)
        raw = w.register_channel("/blob", "flatbuffer", blob)
        bare = w.register_channel("/bare", "cbor", 0)
        for i in range(11):
            t = 1_000_000_000 + i * 100_000_000
            w.add_message(odom, t, b'{"x": 1}', t)
            if i % 2 == 0:
                w.add_message(raw, t, b"\x00" * 10, t)
        w.add_message(bare, 1_000_000_000, b"\xa0", 1_000_000_000)
        w.add_metadata("acme", {"vehicle": "test"})
        w.finish()


def test_info_on_a_file_of_another_tool(tmp_path: Path) -> None:
    path = tmp_path / "foreign.mcap"
    _foreign_file(path)
    info = read_info(path)
    assert info.has_summary and info.library == "acme-logger 2.0"
    by_topic = {t.topic: t for t in info.topics}
    assert by_topic["/odom"].messages == 11 and by_topic["/odom"].schema == "acme.Odometry"
    assert by_topic["/odom"].rate_hz == pytest.approx(10.0)
    assert by_topic["/blob"].messages == 6 and not by_topic["/blob"].known
    assert by_topic["/bare"].schema == "(none)"
    assert info.compression == {"lz4": info.chunks}
    assert info.duration_s == pytest.approx(1.0)
    text = format_info(info)
    assert "schema not in the KeJia log format" in text and "acme-logger" in text


def test_info_json_and_scan_agree_on_a_truncated_foreign_file(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]
                                                             ) -> None:
    path = tmp_path / "foreign.mcap"
    _foreign_file(path)
    assert main(["info", "--json", str(path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["messages"] == 18 and {t["topic"] for t in data["topics"]} == {
        "/odom", "/blob", "/bare"}
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:-40])  # footer gone: scanned
    scanned = read_info(cut)
    assert not scanned.has_summary
    assert {t.topic: t.messages for t in scanned.topics} == {
        t["topic"]: t["messages"] for t in data["topics"]}


def test_info_on_a_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "rec.mcap"
    stats = record(S.SyntheticSource(kinect_hz=10, camera1394=False), path, 2.0,
                   RecorderOptions(clock=FixedLatency()), metadata={"scene": "synthetic"})
    info = read_info(path)
    counts = {t.topic: t.messages for t in info.topics}
    assert counts == dict(stats.written)
    rates = {t.topic: t.rate_hz for t in info.topics}
    assert rates[T.KINECT_RGB] == pytest.approx(10.0)
    assert rates[T.LASER_SCAN] == pytest.approx(40.0)
    assert dict(info.metadata)["recording"]["scene"] == "synthetic"
    assert info.dropped == 0 and all(t.known for t in info.topics)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "/kinect/rgb" in out and "foxglove.RawImage" in out and "dropped:     0" in out


def test_info_errors(tmp_path: Path) -> None:
    with pytest.raises(InfoError, match="cannot read"):
        read_info(tmp_path / "none.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not mcap at all")
    with pytest.raises(InfoError, match="not an MCAP file"):
        read_info(junk)
    assert main(["info", str(junk)]) == 1


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.floats(0.05, 1.0), flip=st.one_of(st.none(), st.floats(0.0, 1.0)))
def test_info_never_crashes_on_damaged_files(tmp_path: Path, cut: float,
                                             flip: float | None) -> None:
    path = tmp_path / "foreign.mcap"
    if not path.exists():
        _foreign_file(path)
    data = bytearray(path.read_bytes())
    if flip is not None:
        data[8 + int(flip * (len(data) - 9))] ^= 0xA5
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data[: max(8, int(cut * len(data)))]))
    info = read_info(damaged)
    assert info.messages <= 18 or flip is not None
    format_info(info)
    json.dumps(info.to_json_dict())
