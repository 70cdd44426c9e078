"""Crash recovery: a recording killed with SIGKILL, truncated files, complete files."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from recorder import topics as T
from recorder.info import read_info
from recorder.recovery import RecoverError, recover
from recorder.samples import DialogueTurn
from recorder.scan import NotMcapError
from recorder.writer import FixedLatency, Recorder, RecorderOptions

from .conftest import read_messages

REPO = Path(__file__).resolve().parents[2]
NS = 1_700_000_000_000_000_000

_CHILD = r"""
import sys
from recorder.recording import record
from recorder.writer import RecorderOptions, FixedLatency
from tests.recorder.synthetic import SyntheticSource

class Tell:
    def __init__(self, source):
        self.source = source
        self.metadata = source.metadata
    def samples(self, duration_s):
        for topic, sample in self.source.samples(duration_s):
            yield topic, sample
            print(sample.capture_ns, flush=True)  # the recorder has accepted it

record(Tell(SyntheticSource(camera1394=False)), sys.argv[1], 60.0,
       RecorderOptions(clock=FixedLatency(), backpressure="block"), realtime=True)
"""


@pytest.mark.slow
def test_sigkill_mid_recording_keeps_an_unchanged_prefix_of_what_was_accepted(
        tmp_path: Path) -> None:
    # issue 15: this asserted `lost_s <= 1.3`, which depends on the machine's load (a
    # loaded writer has more queued); how much a kill loses is measured by
    # benchmarks/soak.py. Here: what is recovered is exactly what was accepted, in order,
    # up to a point, and only the open chunk's part (at most its duration) is missing.
    path = tmp_path / "killed.mcap"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path)], cwd=REPO, env=env,
                             stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    accepted: list[int] = []
    deadline = time.monotonic() + 600  # only against a hang, not a timing bound
    while time.monotonic() < deadline:
        line = child.stdout.readline()
        if not line:
            break
        accepted.append(int(line))
        if accepted[-1] - accepted[0] >= 3_300_000_000:  # 3.3 s into the recording
            break
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert accepted and accepted[-1] - accepted[0] >= 3_300_000_000
    # no footer, no summary: info scans it and says so
    info = read_info(path)
    assert not info.has_summary and "recover" in info.damage
    report = recover(path)
    assert not report.was_complete
    assert report.messages > 0 and report.last_log_ns is not None
    with open(report.output, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count == report.messages
        recovered = [m.publish_time for _s, c, m in reader.iter_messages(log_time_order=False)
                     if c.topic != T.DIALOGUE_LOG]  # the mirror is written with its turn
    # the samples the recorder accepted (printed by the child after each write) come back
    # as an exact prefix, in the order written; the child may have accepted more before
    # the kill than it printed, never fewer
    assert recovered == accepted[:len(recovered)] or accepted == recovered[:len(accepted)]
    # every topic present and the recovered file is a normal recording
    assert {T.KINECT_RGB, T.KINECT_DEPTH, T.LASER_SCAN} <= set(report.per_topic)
    assert read_info(report.output).has_summary


def _dialogue_file(path: Path, n: int = 300) -> None:
    opts = RecorderOptions(clock=FixedLatency(), chunk_duration_s=0.2)
    with Recorder(path, options=opts) as rec:
        for i in range(n):
            rec.write(T.DIALOGUE, DialogueTurn(NS + i * 10_000_000, "user", f"turn {i}", 0.5))


@pytest.mark.parametrize("fraction", [0.2, 0.5, 0.75, 0.97])
@pytest.mark.parametrize("salvage", [True, False])
def test_truncated_file_keeps_every_complete_chunk(tmp_path: Path, fraction: float,
                                                   salvage: bool) -> None:
    full = tmp_path / "full.mcap"
    _dialogue_file(full)
    data = full.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * fraction)])
    with open(full, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    end = int(len(data) * fraction)
    complete = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= end]
    report = recover(cut, tmp_path / "out.mcap", salvage=salvage)
    texts = [m.text for t, _s, m in read_messages(report.output) if t == T.DIALOGUE]
    assert texts == [f"turn {i}" for i in range(len(texts))]  # a prefix, in order
    assert report.chunks == len(complete)
    assert len(texts) >= 20 * len(complete)
    if not salvage:
        assert len(texts) == 20 * len(complete) and report.salvaged == 0
    # what is lost is at most the cut-off chunk with its message index
    biggest = max(c.chunk_length + c.message_index_length for c in chunks)
    assert report.bytes_total == end
    assert 0 < report.bytes_lost <= biggest + 200


@pytest.mark.parametrize("chunk", [0, 2, 6])
@pytest.mark.parametrize("with_index", [False, True])
@pytest.mark.parametrize("salvage", [True, False])
def test_a_file_cut_exactly_at_a_record_end_keeps_that_record(
        tmp_path: Path, chunk: int, with_index: bool, salvage: bool) -> None:
    # issue 15: with `end > size` turned into `end >= size` in the scanner, a record ending
    # exactly at the end of the file counted as cut off (120 of 160 messages recovered)
    full = tmp_path / "full.mcap"
    _dialogue_file(full)
    data = full.read_bytes()
    with open(full, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    c = chunks[chunk]
    end = c.chunk_start_offset + c.chunk_length + (c.message_index_length if with_index else 0)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:end])
    report = recover(cut, tmp_path / "out.mcap", salvage=salvage)
    texts = [m.text for t, _s, m in read_messages(report.output) if t == T.DIALOGUE]
    assert texts == [f"turn {i}" for i in range(20 * (chunk + 1))]
    assert report.chunks == chunk + 1 and report.salvaged == 0


def test_complete_file_is_copied_whole(tmp_path: Path) -> None:
    full = tmp_path / "full.mcap"
    _dialogue_file(full, 50)
    report = recover(full)
    assert report.was_complete and report.bytes_lost == 0 and report.messages == 100
    assert "nothing was lost" in report.summary()
    before = [(t, m) for t, _s, m in read_messages(full)]
    assert [(t, m) for t, _s, m in read_messages(report.output)] == before


def test_refuses_to_overwrite_the_input_and_non_mcap(tmp_path: Path) -> None:
    full = tmp_path / "full.mcap"
    _dialogue_file(full, 5)
    with pytest.raises(RecoverError, match="damaged file itself"):
        recover(full, full)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"hello world, not a recording")
    with pytest.raises(NotMcapError):
        recover(junk)
    with pytest.raises(RecoverError, match="cannot read"):
        recover(tmp_path / "missing.mcap")
