"""The Recorder: bad input, full disks, overflow accounting, chunking, splitting, determinism."""

from __future__ import annotations

import hashlib
import io
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from recorder import topics as T
from recorder.errors import RecorderError
from recorder.info import read_info
from recorder.recording import Progress, record
from recorder.recovery import recover
from recorder.samples import ColorImage, DepthImage, DialogueTurn
from recorder.topics import UnknownTopicError
from recorder.writer import (
    RECORDER_STATS,
    RECORDING_METADATA,
    BadSampleError,
    ClockError,
    DiskFullError,
    FixedLatency,
    OutputError,
    Recorder,
    RecorderClosedError,
    RecorderOptions,
    split_path,
)

from . import synthetic as S
from .conftest import iter_raw, read_messages
from .gated import GatedDisk, GatedFile

NS = S.START_NS
SIM = RecorderOptions(clock=FixedLatency())


def _turn(i: int) -> DialogueTurn:
    return DialogueTurn(NS + i * 10_000_000, "user", f"utterance {i}", 0.9)


def _metadata(path: Path) -> dict[str, dict[str, str]]:
    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


# ---------------------------------------------------------------------- bad input
def test_unknown_topic_is_named(tmp_mcap: Path) -> None:
    with Recorder(tmp_mcap, options=SIM) as rec:
        rec.write(T.DIALOGUE, _turn(0))
        with pytest.raises(UnknownTopicError, match="/kinect/rbg"):
            rec.write("/kinect/rbg", _turn(1))
        rec.write(T.DIALOGUE, _turn(2))
    assert [m.text for t, _s, m in read_messages(tmp_mcap) if t == T.DIALOGUE] == [
        "utterance 0", "utterance 2"]


@pytest.mark.parametrize(("topic", "data", "match"), [
    (T.KINECT_RGB, np.zeros((480, 640), np.uint8), "shape"),
    (T.KINECT_RGB, np.zeros((480, 640, 3), np.float32), "uint8"),
    (T.KINECT_RGB, np.zeros((240, 320, 3), np.uint8), r"\(480, 640, 3\)"),
    (T.CAMERA1394_IMAGE, np.zeros((480, 640, 3), np.uint8), r"\(960, 1280, 3\)"),
])
def test_wrong_image_shape_or_dtype(tmp_mcap: Path, topic: str, data: np.ndarray,
                                    match: str) -> None:
    with Recorder(tmp_mcap, options=SIM) as rec, pytest.raises(BadSampleError, match=match):
        rec.write(topic, ColorImage(NS, T.KINECT_FRAME, data))


def test_wrong_depth_dtype_and_wrong_sample_type(tmp_mcap: Path) -> None:
    with Recorder(tmp_mcap, options=SIM) as rec:
        with pytest.raises(BadSampleError, match="uint16"):
            rec.write(T.KINECT_DEPTH, DepthImage(NS, T.KINECT_FRAME,
                                                 np.zeros((480, 640), np.float32)))
        with pytest.raises(BadSampleError, match="takes DepthImage, not ColorImage"):
            rec.write(T.KINECT_DEPTH, S.color(NS, np.random.default_rng(0)))
        with pytest.raises(BadSampleError, match="mirror"):
            rec.write(T.DIALOGUE_LOG, _turn(0))
        with pytest.raises(BadSampleError, match=r"kejia\.KnowledgeBase"):
            rec.write(T.KB, _turn(0))


def test_non_monotonic_clock_is_refused_and_earlier_data_kept(tmp_mcap: Path) -> None:
    with Recorder(tmp_mcap, options=SIM) as rec:
        rec.write(T.DIALOGUE, _turn(5))
        with pytest.raises(ClockError, match=r"non-monotonic clock on /dialogue"):
            rec.write(T.DIALOGUE, _turn(4))
        rec.write(T.LASER_SCAN, S.laser(NS, np.random.default_rng(0)))  # other topics: own clock
        rec.write(T.DIALOGUE, _turn(5))  # equal capture times are allowed
    assert [t for t, _s, _m in read_messages(tmp_mcap)].count(T.DIALOGUE) == 2


def test_unwritable_paths(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="no-such-dir"):
        Recorder(tmp_path / "no-such-dir" / "x.mcap").open()
    with pytest.raises(OutputError, match="cannot write"):
        Recorder(tmp_path).open()  # a directory


def test_full_disk_dev_full() -> None:
    rec = Recorder("/dev/full", options=SIM)
    with pytest.raises(DiskFullError, match="disk full while writing /dev/full"):
        rec.open()


class _SmallDisk(io.BytesIO):
    """A stream that fails with ENOSPC once ``capacity`` bytes are written."""

    def __init__(self, capacity: int) -> None:
        super().__init__()
        self.capacity = capacity

    def write(self, data) -> int:  # type: ignore[no-untyped-def, override]
        if self.tell() + len(data) > self.capacity:
            import errno

            raise OSError(errno.ENOSPC, "No space left on device")
        return super().write(data)


def test_full_disk_keeps_what_was_written(tmp_path: Path) -> None:
    disk = _SmallDisk(60_000)
    rec = Recorder(disk, options=replace(SIM, chunk_duration_s=0.05, compression="none"))
    rec.open()
    with pytest.raises(DiskFullError):
        for i in range(2000):
            rec.write(T.DIALOGUE, _turn(i))
            time.sleep(0.0005)
        rec.close()
    # the bytes that reached the disk are a readable (recoverable) recording
    damaged = tmp_path / "full.mcap"
    damaged.write_bytes(disk.getvalue())
    report = recover(damaged)
    texts = [m.text for t, _s, m in read_messages(report.output) if t == T.DIALOGUE]
    assert len(texts) > 10
    assert texts == [f"utterance {i}" for i in range(len(texts))]


def test_write_after_close(tmp_mcap: Path) -> None:
    rec = Recorder(tmp_mcap, options=SIM)
    with rec:
        rec.write(T.DIALOGUE, _turn(0))
    with pytest.raises(RecorderClosedError):
        rec.write(T.DIALOGUE, _turn(1))


def test_bad_options() -> None:
    with pytest.raises(RecorderError, match="compression"):
        RecorderOptions(compression="gzip")  # type: ignore[arg-type]
    with pytest.raises(UnknownTopicError):
        RecorderOptions(topics=frozenset({"/nope"}))
    with pytest.raises(RecorderError, match="not a mirror"):
        RecorderOptions(mirrors=frozenset({T.DIALOGUE}))


# ---------------------------------------------------------------------- overflow
def test_queue_overflow_is_counted_per_topic_and_recorded(tmp_path: Path) -> None:
    # the writer held still by a gated disk: what is dropped is decided here, not by timing
    stream = GatedDisk()
    opts = replace(SIM, queue_messages=4, chunk_size=1, compression="none",
                   background_io=False)
    rec = Recorder(stream, options=opts)
    accepted = {T.DIALOGUE: 0, T.LASER_SCAN: 0}
    rng = np.random.default_rng(0)
    with rec:
        stream.hold()
        accepted[T.DIALOGUE] += rec.write(T.DIALOGUE, _turn(0))  # taken, then blocks writing
        assert stream.entered.wait(60)
        accepted[T.LASER_SCAN] += rec.write(T.LASER_SCAN, S.laser(NS, rng))
        for i in range(1, 60):
            accepted[T.DIALOGUE] += rec.write(T.DIALOGUE, _turn(i))
            accepted[T.LASER_SCAN] += rec.write(T.LASER_SCAN, S.laser(NS + i, rng))
        stream.release()
    stats = rec.stats
    assert accepted == {T.DIALOGUE: 3, T.LASER_SCAN: 2}  # the one taken, then 4 in the queue
    assert stats.total_dropped == 115
    for topic in accepted:
        assert stats.received[topic] == 60
        assert stats.dropped.get(topic, 0) == 60 - accepted[topic]
    path = tmp_path / "slow.mcap"
    path.write_bytes(stream.getvalue())
    written = [t for t, _s, _m in read_messages(path)]
    assert written.count(T.DIALOGUE) == accepted[T.DIALOGUE]
    assert written.count(T.LASER_SCAN) == accepted[T.LASER_SCAN]
    rs = _metadata(path)[RECORDER_STATS]
    assert int(rs["dropped_total"]) == stats.total_dropped
    assert int(rs[f"dropped:{T.DIALOGUE}"]) == stats.dropped[T.DIALOGUE]
    info = read_info(path)
    assert info.dropped == stats.total_dropped
    # sequence numbers count every received sample, so gaps show where drops happened
    seqs = [m.sequence for _s, c, m in iter_raw(path) if c.topic == T.DIALOGUE]
    assert seqs == [0, 1, 2]


@pytest.mark.parametrize("capacity", [1, 3, 8])
def test_the_queue_holds_exactly_queue_messages(capacity: int) -> None:
    # issue 15: a queue of N+1 instead of N went unnoticed; with the writer held still, the
    # queue takes exactly `queue_messages` samples and drops the rest, counting each
    stream = GatedDisk()
    opts = replace(SIM, queue_messages=capacity, chunk_size=1, compression="none",
                   background_io=False)
    rec = Recorder(stream, options=opts)
    with rec:
        stream.hold()
        assert rec.write(T.DIALOGUE, _turn(0))  # the writer takes it and blocks writing it
        assert stream.entered.wait(60)
        accepted = [rec.write(T.DIALOGUE, _turn(i)) for i in range(1, capacity + 6)]
        stream.release()
    assert accepted == [True] * capacity + [False] * 5
    assert rec.stats.dropped[T.DIALOGUE] == 5
    assert rec.stats.written[T.DIALOGUE] == capacity + 1


def test_each_split_file_counts_only_its_own_drops(tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    # issue 15: when the per-file drop baseline was never reset, recorder_stats of split
    # files became cumulative and nothing noticed
    import recorder.writer as writer_module

    gate = GatedDisk()
    real_open = writer_module.open_locked
    monkeypatch.setattr(writer_module, "open_locked",
                        lambda *a, **k: GatedFile(real_open(*a, **k), gate))
    opts = replace(SIM, queue_messages=2, chunk_size=1, compression="none",
                   background_io=False, split_duration_s=1.0)
    path = tmp_path / "s.mcap"
    with Recorder(path, options=opts) as rec:
        gate.hold()
        assert rec.write(T.DIALOGUE, _turn(0))
        assert gate.entered.wait(60)
        first = [rec.write(T.DIALOGUE, _turn(i)) for i in range(1, 6)]  # 2 fit, 3 dropped
        gate.release()
        accepted = 3
        for i in range(6):  # 2 s later, each once the queue is empty: a second file, no drops
            deadline = time.monotonic() + 60
            while rec.stats.written.get(T.DIALOGUE, 0) < accepted:
                assert time.monotonic() < deadline, "the writer did not drain its queue"
                time.sleep(0.002)
            assert rec.write(T.DIALOGUE, DialogueTurn(NS + 2_000_000_000 + i * 1000, "user",
                                                      f"late {i}", 0.5))
            accepted += 1
    assert first == [True, True, False, False, False]
    files = sorted(tmp_path.glob("s_*.mcap"))
    assert len(files) == 2
    per_file = [_metadata(f)[RECORDER_STATS] for f in files]
    assert [int(m["dropped_total"]) for m in per_file] == [3, 0]
    assert [m.get(f"dropped:{T.DIALOGUE}") for m in per_file] == ["3", None]
    assert rec.stats.total_dropped == 3


def test_producer_does_not_block_on_a_stalled_writer() -> None:
    gate = threading.Event()

    class Stalled(io.BytesIO):
        def write(self, data) -> int:  # type: ignore[no-untyped-def, override]
            if self.tell() > 2000:
                gate.wait(30)
            return super().write(data)

    rec = Recorder(Stalled(), options=replace(SIM, queue_messages=8, chunk_size=1))
    rec.open()
    done = [rec.write(T.DIALOGUE, _turn(i)) for i in range(200)]  # returns, never hangs
    gate.set()
    rec.close()
    assert done.count(False) == rec.stats.dropped[T.DIALOGUE] > 0


# ---------------------------------------------------------------------- chunks and files
def test_chunks_span_at_most_the_chunk_duration(tmp_mcap: Path) -> None:
    stats = record(S.SyntheticSource(camera1394=False, ground_truth=False, kinect_hz=4),
                   tmp_mcap, 3.5,
                   replace(SIM, chunk_size=1 << 30))
    with open(tmp_mcap, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) >= 4
    assert all(c.message_end_time - c.message_start_time < 1_000_000_000 for c in chunks)
    assert stats.chunks == len(chunks)


def test_recording_metadata_and_times(tmp_mcap: Path) -> None:
    meta = {"robot": "kejia", "session": "s1", "scene": "table1"}
    with Recorder(tmp_mcap, metadata=meta, options=replace(SIM, clock=FixedLatency(7))) as rec:
        rec.write(T.DIALOGUE, _turn(3))
    md = _metadata(tmp_mcap)
    rec_meta = md[RECORDING_METADATA]
    assert {k: rec_meta[k] for k in meta} == meta
    assert rec_meta["software"].startswith("kejia")
    assert rec_meta["compression"] == "zstd"
    (_schema, _channel, message), = [r for r in iter_raw(tmp_mcap) if r[1].topic == T.DIALOGUE]
    assert message.publish_time == _turn(3).capture_ns
    assert message.log_time == _turn(3).capture_ns + 7


def test_topic_filter(tmp_mcap: Path) -> None:
    opts = replace(SIM, topics=frozenset({T.DIALOGUE}))
    with Recorder(tmp_mcap, options=opts) as rec:
        assert rec.write(T.DIALOGUE, _turn(0))
        assert not rec.write(T.LASER_SCAN, S.laser(NS, np.random.default_rng(0)))
    assert rec.stats.skipped == {T.LASER_SCAN: 1}
    assert {t for t, _s, _m in read_messages(tmp_mcap)} == {T.DIALOGUE, T.DIALOGUE_LOG}


def test_split_by_duration(tmp_mcap: Path) -> None:
    opts = replace(SIM, split_duration_s=1.0)
    with Recorder(tmp_mcap, options=opts) as rec:
        for i in range(350):  # 3.5 s of turns every 10 ms
            rec.write(T.DIALOGUE, _turn(i))
    files = rec.stats.files
    assert files == tuple(split_path(tmp_mcap, i) for i in range(4))
    texts = [m.text for f in files for t, _s, m in read_messages(f) if t == T.DIALOGUE]
    assert texts == [f"utterance {i}" for i in range(350)]
    for i, f in enumerate(files):
        md = _metadata(f)
        assert md[RECORDING_METADATA]["file_index"] == str(i)
        assert RECORDER_STATS in md


def test_split_by_size(tmp_mcap: Path) -> None:
    rng = np.random.default_rng(0)
    opts = replace(SIM, split_size=3_000_000, compression="none", chunk_size=1_000_000)
    with Recorder(tmp_mcap, options=opts) as rec:
        for i in range(20):
            rec.write(T.KINECT_DEPTH, S.depth(NS + i * 33_333_333, rng))
    files = rec.stats.files
    assert len(files) >= 4
    sizes = [f.stat().st_size for f in files]
    assert max(sizes) < 3_000_000 + 2 * 640 * 480 * 2 + 100_000
    assert sum(len(read_messages(f)) for f in files) == 20


def test_same_source_and_seed_give_a_byte_identical_file(tmp_path: Path) -> None:
    digests = []
    for name in ("a.mcap", "b.mcap"):
        record(S.SyntheticSource(seed=3, kinect_hz=5), tmp_path / name, 1.2, SIM)
        digests.append(hashlib.sha256((tmp_path / name).read_bytes()).hexdigest())
    assert digests[0] == digests[1]


def test_record_reports_progress_and_paces_in_realtime(tmp_mcap: Path) -> None:
    # issue 15: this needed 0.9 s of wall time; the wall clock is injected now
    reports: list[Progress] = []
    wall = [5_000_000_000]  # a clock that moves only when the recorder sleeps
    slept: list[float] = []

    def sleep(seconds: float) -> None:
        slept.append(seconds)
        wall[0] += round(seconds * 1e9)

    stats = record(S.SyntheticSource(camera1394=False, ground_truth=False, kinect_hz=5), tmp_mcap,
                   1.0, SIM, realtime=True, progress=reports.append, progress_every_s=0.25,
                   wall_ns=lambda: wall[0], sleep=sleep)
    assert stats.start_ns is not None and stats.end_ns is not None
    span_s = (stats.end_ns - stats.start_ns) / 1e9
    # each sample waits until its capture time after the first: the waits add up to the span
    assert sum(slept) == pytest.approx(span_s, abs=1e-6) and span_s > 0.9
    assert all(s > 0 for s in slept)
    assert stats.realtime_factor == pytest.approx(1.0)
    assert len(reports) >= 4
    assert reports[-1].received == sum(stats.received.values())
    assert [r.elapsed_s for r in reports] == sorted(r.elapsed_s for r in reports)


@pytest.mark.parametrize("compression", ["none", "lz4", "zstd"])
def test_threads_do_not_change_the_bytes(tmp_path: Path, compression: str) -> None:
    from recorder.logformat import CodecOptions
    from recorder.mcapfile import Compression
    from recorder.topics import ImageCodec

    digests = set()
    base = replace(SIM, compression=Compression(compression), chunk_size=300_000,
                   codecs=CodecOptions(rgb=ImageCodec.JPEG, depth=ImageCodec.PNG))
    for threads in ((False, 0), (True, 0), (False, 3), (True, 2)):
        opts = replace(base, background_io=threads[0], encode_threads=threads[1])
        path = tmp_path / f"t{threads}.mcap"
        record(S.SyntheticSource(seed=5, kinect_hz=6, camera1394=False), path, 1.0, opts)
        digests.add(hashlib.sha256(path.read_bytes()).hexdigest())
    assert len(digests) == 1
