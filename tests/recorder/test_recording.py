"""recorder.record: validation before opening, real-time factor, early stops, size estimate."""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest
from mcap.reader import make_reader

from recorder import record
from recorder import topics as T
from recorder.errors import RecorderError
from recorder.options import RECORDER_STATS, FixedLatency, RecorderOptions
from recorder.recording import realtime_note
from recorder.samples import DialogueTurn, Sample

from . import synthetic as S

SIM = RecorderOptions(clock=FixedLatency())


def _stats(path: Path) -> dict[str, str]:
    with open(path, "rb") as f:
        meta = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    return meta[RECORDER_STATS]


class _Slow:
    """Dialogue turns every 10 ms of capture time, each taking 30 ms to produce."""

    metadata: Mapping[str, str] = {"source": "slow"}

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]:
        for i in range(int(duration_s / 0.01)):
            time.sleep(0.03)
            yield T.DIALOGUE, DialogueTurn(S.START_NS + i * 10_000_000, "user", f"{i}", 1.0)


class _Interrupted:
    metadata: Mapping[str, str] = {"source": "interrupted"}

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]:
        for i in range(10):
            yield T.DIALOGUE, DialogueTurn(S.START_NS + i * 100_000_000, "user", f"{i}", 1.0)
        raise KeyboardInterrupt


def test_a_source_slower_than_real_time_is_reported(tmp_mcap: Path) -> None:
    # issue 7, case 8: --realtime at 0.6 of real time said "0 dropped" and nothing else
    stats = record(_Slow(), tmp_mcap, 0.3, SIM, realtime=True)
    assert stats.realtime_factor is not None and stats.realtime_factor < 0.9
    assert stats.total_dropped == 0
    stored = _stats(tmp_mcap)
    assert float(stored["realtime_factor"]) == pytest.approx(stats.realtime_factor, abs=2e-3)
    assert "could not keep up" in realtime_note(stats.realtime_factor)
    assert "kept up" in realtime_note(1.0)


def test_an_interrupted_recording_says_what_was_recorded(tmp_mcap: Path) -> None:
    # issue 7, case 8: after an interrupt the metadata still held the requested duration
    with pytest.raises(KeyboardInterrupt):
        record(_Interrupted(), tmp_mcap, 60.0, SIM)
    stored = _stats(tmp_mcap)
    assert stored["stopped"] == "interrupted"
    assert float(stored["requested_duration_s"]) == 60.0
    assert float(stored["recorded_duration_s"]) == pytest.approx(0.9)
    assert stored["duration_s"] == "0.900"  # the file's metadata: what was recorded
    assert stored["messages_total"] == "20"
    with open(tmp_mcap, "rb") as f:
        recording = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}["recording"]
    assert recording["requested_duration_s"] == "60.0"
    assert "duration_s" not in recording  # nothing in the file claims the 60 s were recorded


def test_a_whole_unpaced_recording_has_no_wall_clock_keys(tmp_mcap: Path) -> None:
    stats = record(S.SyntheticSource(kinect_hz=2, camera1394=False), tmp_mcap, 1.0, SIM)
    assert stats.realtime_factor is None and stats.stopped == ""
    stored = _stats(tmp_mcap)
    assert not {"realtime_factor", "stopped", "recorded_duration_s"} & set(stored)
    assert stats.start_ns is not None and stats.end_ns is not None
    assert stored["duration_s"] == f"{(stats.end_ns - stats.start_ns) / 1e9:.3f}" == "0.975"


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), 0.0, -1.0, "soon"])
def test_invalid_duration_is_refused_before_the_file_is_opened(tmp_mcap: Path,
                                                               bad: object) -> None:
    tmp_mcap.write_bytes(b"precious")
    with pytest.raises(RecorderError, match="duration"):
        record(S.SyntheticSource(), tmp_mcap, bad, SIM)  # type: ignore[arg-type]
    assert tmp_mcap.read_bytes() == b"precious"


def test_overwrite_false_refuses_and_make_parents_creates(tmp_path: Path) -> None:
    existing = tmp_path / "x.mcap"
    existing.write_bytes(b"precious")
    with pytest.raises(RecorderError, match="exists"):
        record(S.SyntheticSource(kinect_hz=2), existing, 0.5, SIM, overwrite=False)
    assert existing.read_bytes() == b"precious"
    nested = tmp_path / "a" / "b" / "x.mcap"
    record(S.SyntheticSource(kinect_hz=2), nested, 0.5, SIM, make_parents=True)
    assert nested.exists()


@pytest.mark.parametrize(("rgb", "depth"), [("raw", "raw"), ("jpeg", "png")])
def test_the_size_estimate_is_close_to_the_file(tmp_mcap: Path, rgb: str, depth: str) -> None:
    from recorder.logformat import CodecOptions

    opts = RecorderOptions(clock=FixedLatency(), codecs=CodecOptions(rgb=rgb, depth=depth))
    seen = []
    stats = record(S.SyntheticSource(kinect_hz=4, camera1394=False), tmp_mcap, 2.0, opts,
                   on_size_estimate=seen.append)
    assert len(seen) == 1
    actual = stats.bytes_written / 2.0
    assert 0.7 * actual < seen[0].bytes_per_s < 1.5 * actual
    assert set(seen[0].per_topic) >= {T.KINECT_RGB, T.KINECT_DEPTH, T.LASER_SCAN}


def test_split_parts_are_refused_or_replaced_whole(tmp_path: Path) -> None:
    from dataclasses import replace

    split = replace(SIM, split_duration_s=0.5)
    source = S.SyntheticSource(kinect_hz=2, camera1394=False)
    base = tmp_path / "long.mcap"
    first = record(source, base, 1.4, split)
    assert [f.name for f in first.files] == ["long_000.mcap", "long_001.mcap", "long_002.mcap"]
    with pytest.raises(RecorderError, match=r"long_000\.mcap exists"):
        record(source, base, 0.4, split, overwrite=False)
    again = record(source, base, 0.4, split, overwrite=True)
    assert [f.name for f in again.files] == ["long_000.mcap"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long_000.mcap"]  # no stale parts
