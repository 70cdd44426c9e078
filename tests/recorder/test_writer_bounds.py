"""The writer at its bounds (issue 15: the mutation run found these unpinned): the queue's
byte bound, the time a blocked producer waited (on an injected monotonic clock, exact to
the nanosecond), splitting at exactly ``split_size``, a capture time of 0, a message
without one, a custom topic table, a split part that cannot be created.

The writer is held still by a gated disk (its writes block until the test opens the
gate), so what the queue holds is decided by the test, never by timing."""

from __future__ import annotations

import io
import threading
import time
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest
from mcap.reader import make_reader

from recorder import topics as T
from recorder.proto.kejia.knowledge_base_pb2 import KnowledgeBase
from recorder.samples import DialogueTurn
from recorder.topics import UnknownTopicError, topic_spec
from recorder.writer import (
    RECORDER_STATS,
    ClockError,
    FixedLatency,
    OutputError,
    Recorder,
    RecorderOptions,
    split_path,
)

from . import synthetic as S
from .conftest import read_messages
from .gated import GatedDisk

NS = S.START_NS
S_NS = 1_000_000_000
# the writer thread writes each sample itself, at once, with no mirror: one message each
STILL = RecorderOptions(clock=FixedLatency(), chunk_size=1, compression="none",
                        background_io=False, encode_threads=0, mirrors=frozenset())
DEPTH_BYTES = 480 * 640 * 2  # what a depth frame takes in the queue: its pixels


def _turn(i: int, text: str = "") -> DialogueTurn:
    return DialogueTurn(NS + i * 10_000_000, "user", text or f"utterance {i:03d}", 0.9)


def _stats_of(data: bytes) -> dict[str, str]:
    reader = make_reader(io.BytesIO(data))
    return next(dict(m.metadata) for m in reader.iter_metadata() if m.name == RECORDER_STATS)


def _wait_written(rec: Recorder, n: int) -> None:
    deadline = time.monotonic() + 60  # only against a hang, not a timing bound
    while rec.stats.written.get(T.DIALOGUE, 0) < n:
        assert time.monotonic() < deadline, "the writer did not drain its queue"
        time.sleep(0.001)


# ---------------------------------------------------------------------- the queue's bytes
@pytest.mark.parametrize(("queue_bytes", "fits"), [
    (3 * DEPTH_BYTES, 3), (3 * DEPTH_BYTES - 1, 2), (DEPTH_BYTES, 1), (1, 1)])
def test_the_queue_holds_exactly_queue_bytes(queue_bytes: int, fits: int) -> None:
    # a sample fits while the queued bytes with it stay within queue_bytes; one sample
    # always fits in an empty queue, however large
    stream = GatedDisk()
    rng = np.random.default_rng(0)
    rec = Recorder(stream, options=replace(STILL, queue_messages=100, queue_bytes=queue_bytes))
    with rec:
        stream.hold()
        assert rec.write(T.KINECT_DEPTH, S.depth(NS, rng))  # taken, then blocks the writer
        assert stream.entered.wait(60)
        accepted = [rec.write(T.KINECT_DEPTH, S.depth(NS + i, rng)) for i in range(1, fits + 4)]
        stream.release()
    assert accepted == [True] * fits + [False] * 3
    assert rec.stats.dropped[T.KINECT_DEPTH] == 3
    assert rec.stats.written[T.KINECT_DEPTH] == fits + 1


# ---------------------------------------------------------------------- blocked time
class _Readings:
    """A monotonic clock that returns the given readings in turn and signals each read."""

    def __init__(self, *readings_ns: int) -> None:
        self.left = list(readings_ns)
        self.read = threading.Semaphore(0)

    def __call__(self) -> int:
        value = self.left.pop(0)
        self.read.release()
        return value


def test_block_backpressure_counts_exactly_the_time_the_producer_waited() -> None:
    # two waits, of 1.5 s and of 600,000 s (long enough that a wrong divisor shows in the
    # printed milliseconds), read on the injected clock: the recorder adds them up
    waits = (1_500_000_000, 600_000 * S_NS)
    clock = _Readings(10 * S_NS, 10 * S_NS + waits[0], 50 * S_NS, 50 * S_NS + waits[1])
    stream = GatedDisk()
    opts = replace(STILL, queue_messages=2, backpressure="block")
    rec = Recorder(stream, options=opts, monotonic_ns=clock)
    results: list[bool] = []
    with rec:
        for episode in range(len(waits)):
            _wait_written(rec, 4 * episode)  # the writer is idle: the next write blocks it
            stream.hold()
            base = 4 * episode
            assert rec.write(T.DIALOGUE, _turn(base))  # the writer takes it, blocks writing
            assert stream.entered.wait(60)
            assert rec.write(T.DIALOGUE, _turn(base + 1))
            assert rec.write(T.DIALOGUE, _turn(base + 2))  # the queue is full
            producer = threading.Thread(
                target=lambda b=base: results.append(rec.write(T.DIALOGUE, _turn(b + 3))))
            producer.start()
            assert clock.read.acquire(timeout=60)  # the producer found it full: it waits
            waiting = rec.stats  # a snapshot while it waits: this wait is not counted yet
            assert waiting.blocked_s == sum(waits[:episode]) / 1e9
            assert producer.is_alive()  # it cannot return before the writer frees a place
            assert waiting.received[T.DIALOGUE] == base + 4
            stream.release()
            producer.join(60)
            assert not producer.is_alive() and clock.read.acquire(timeout=60)
            assert rec.stats.blocked_s == sum(waits[: episode + 1]) / 1e9
    assert results == [True, True] and not clock.left  # read once as it waits, once after
    assert rec.stats.blocked_s == 600_001.5
    assert rec.stats.written[T.DIALOGUE] == 8 and rec.stats.total_dropped == 0
    assert _stats_of(stream.getvalue())["blocked_s"] == "600001.500"


def test_block_backpressure_waits_on_the_byte_bound_too() -> None:
    # a queue full by its bytes (not its count) makes a blocking producer wait until the
    # writer frees them, then takes the sample: nothing is dropped
    clock = _Readings(10 * S_NS, 12 * S_NS)
    stream = GatedDisk()
    rng = np.random.default_rng(0)
    opts = replace(STILL, queue_messages=100, queue_bytes=2 * DEPTH_BYTES,
                   backpressure="block")
    rec = Recorder(stream, options=opts, monotonic_ns=clock)
    results: list[bool] = []
    with rec:
        stream.hold()
        assert rec.write(T.KINECT_DEPTH, S.depth(NS, rng))  # taken, then blocks the writer
        assert stream.entered.wait(60)
        assert rec.write(T.KINECT_DEPTH, S.depth(NS + 1, rng))
        assert rec.write(T.KINECT_DEPTH, S.depth(NS + 2, rng))  # two frames' bytes: full
        frame = S.depth(NS + 3, rng)
        producer = threading.Thread(target=lambda: results.append(
            rec.write(T.KINECT_DEPTH, frame)))
        producer.start()
        assert clock.read.acquire(timeout=60)  # it found the bytes full: it waits
        assert producer.is_alive()
        stream.release()
        producer.join(60)
        assert not producer.is_alive()
    assert results == [True]
    assert rec.stats.blocked_s == 2.0
    assert rec.stats.written[T.KINECT_DEPTH] == 4 and rec.stats.total_dropped == 0


def test_a_long_recordings_duration_is_printed_to_the_millisecond() -> None:
    stream = io.BytesIO()
    with Recorder(stream, options=STILL) as rec:
        assert rec.write(T.DIALOGUE, _turn(0))
        assert rec.write(T.DIALOGUE, DialogueTurn(NS + 600_001_500_000_000, "user", "late"))
    assert _stats_of(stream.getvalue())["duration_s"] == "600001.500"


# ---------------------------------------------------------------------- splitting
@pytest.mark.parametrize("extra", [0, 1])
def test_a_file_is_split_when_its_bytes_reach_split_size(tmp_path: Path, extra: int) -> None:
    # one open chunk: before message k the file holds what precedes the chunk (magic,
    # header, metadata, schema, channel) plus the first k message records in the open
    # chunk; the file is split before the first message at which that reaches split_size
    opts = replace(STILL, chunk_size=1 << 30, chunk_duration_s=100.0)
    turns = [_turn(i) for i in range(8)]
    with Recorder(tmp_path / "ref.mcap", options=opts) as rec:
        for turn in turns:
            assert rec.write(T.DIALOGUE, turn)
    with open(tmp_path / "ref.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        (chunk,) = summary.chunk_indexes
        sizes = [9 + 22 + len(m.data) for _s, _c, m in reader.iter_messages()]
    k = 3
    split = replace(opts, split_size=chunk.chunk_start_offset + sum(sizes[:k]) + extra)
    path = tmp_path / "s.mcap"
    with Recorder(path, options=split) as rec:
        for turn in turns:
            assert rec.write(T.DIALOGUE, turn)
    files = rec.stats.files
    per_file = [[m.text for _t, _s, m in read_messages(f)] for f in files]
    assert len(per_file[0]) == k + extra
    assert [t for texts in per_file for t in texts] == [t.text for t in turns]
    assert files[0] == split_path(path, 0) and len(files) >= 2


def test_a_split_part_that_cannot_be_created_keeps_the_finished_part(tmp_path: Path) -> None:
    path = tmp_path / "s.mcap"
    split_path(path, 1).mkdir()  # the second part's name is taken by a folder
    rec = Recorder(path, options=replace(STILL, split_duration_s=1.0))
    rec.open()
    for i in range(3):  # 0, 0.6 and 1.2 s: the third starts the second part
        assert rec.write(T.DIALOGUE, DialogueTurn(NS + i * 600_000_000, "user", f"t{i}"))
    with pytest.raises(OutputError, match=r"cannot write .*s_001\.mcap"):
        rec.close()
    assert rec.stats.files == (split_path(path, 0),)
    assert [m.text for _t, _s, m in read_messages(split_path(path, 0))] == ["t0", "t1"]
    with open(split_path(path, 0), "rb") as f:
        stats = next(dict(m.metadata) for m in make_reader(f).iter_metadata()
                     if m.name == RECORDER_STATS)
    assert stats["messages_total"] == "2"


# ---------------------------------------------------------------------- what write() takes
def test_a_capture_time_of_zero_is_a_time_and_a_negative_one_is_refused() -> None:
    stream = io.BytesIO()
    with Recorder(stream, options=STILL) as rec:
        assert rec.write(T.DIALOGUE, DialogueTurn(0, "user", "at the epoch"))
        with pytest.raises(ClockError, match="negative capture time -1 on /laser/scan"):
            rec.write(T.LASER_SCAN, S.laser(-1, np.random.default_rng(0)))
    reader = make_reader(io.BytesIO(stream.getvalue()))
    assert [(c.topic, m.publish_time) for _s, c, m in reader.iter_messages()] == [
        (T.DIALOGUE, 0)]


def test_a_message_without_a_capture_time_is_refused() -> None:
    with Recorder(io.BytesIO(), options=STILL) as rec:
        with pytest.raises(ClockError, match="a message on /kb needs capture_ns"):
            rec.write(T.KB, KnowledgeBase())
        assert rec.write(T.KB, KnowledgeBase(), capture_ns=NS)
    assert dict(rec.stats.written) == {T.KB: 1}


def test_write_checks_the_options_own_topic_table() -> None:
    other = replace(topic_spec(T.DIALOGUE), name="/robot2/dialogue")
    table = MappingProxyType({T.LASER_SCAN: topic_spec(T.LASER_SCAN), other.name: other})
    stream = io.BytesIO()
    with Recorder(stream, options=replace(STILL, topic_table=table)) as rec:
        assert rec.write("/robot2/dialogue", _turn(0))
        with pytest.raises(UnknownTopicError, match="known topics: /laser/scan, /robot2/dialogue"):
            rec.write(T.DIALOGUE, _turn(1))
    assert [t for t, _s, _m in read_messages(io.BytesIO(stream.getvalue()))] == [
        "/robot2/dialogue"]
