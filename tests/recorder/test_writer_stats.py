"""The writer's accounting, value by value: each split file's ``recorder_stats`` record
and the recording's :class:`RecordingStats` against what the files hold (issue 15: the
mutation run found these values unchecked)."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from recorder import topics as T
from recorder.samples import DialogueTurn
from recorder.writer import RECORDER_STATS, FixedLatency, Recorder, RecorderOptions

from . import synthetic as S

NS = S.START_NS


def _turn(i: int) -> DialogueTurn:
    return DialogueTurn(NS + i * 250_000_000, "user", f"utterance {i}", 0.9)


def _file_facts(path: Path) -> tuple[dict[str, str], dict[str, int], list[int], int]:
    """(recorder_stats, messages per topic, log times, chunks) of one file."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        stats = next(dict(m.metadata) for m in reader.iter_metadata()
                     if m.name == RECORDER_STATS)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        per_topic: dict[str, int] = {}
        times = []
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            per_topic[channel.topic] = per_topic.get(channel.topic, 0) + 1
            times.append(message.log_time)
        return stats, per_topic, times, summary.statistics.chunk_count


def test_split_files_and_the_recording_account_for_every_message(tmp_path: Path) -> None:
    opts = RecorderOptions(clock=FixedLatency(), queue_messages=777, queue_bytes=12_345_678,
                           chunk_size=1, compression="none", background_io=False,
                           split_duration_s=1.0)
    path = tmp_path / "s.mcap"
    rng = np.random.default_rng(0)
    with Recorder(path, options=opts) as rec:
        for i in range(10):  # 2.5 s of dialogue and laser: three files
            assert rec.write(T.DIALOGUE, _turn(i))
            assert rec.write(T.LASER_SCAN, S.laser(NS + i * 250_000_000 + 1, rng))
    files = sorted(tmp_path.glob("s_*.mcap"))
    assert len(files) == 3
    total: dict[str, int] = {}
    chunks = 0
    for f in files:
        stats, per_topic, times, n_chunks = _file_facts(f)
        assert stats["messages_total"] == str(sum(per_topic.values()))
        for topic, n in per_topic.items():
            if topic in (T.DIALOGUE, T.LASER_SCAN):
                assert stats[f"messages:{topic}"] == str(n)
            total[topic] = total.get(topic, 0) + n
        assert stats["duration_s"] == f"{(max(times) - min(times)) / 1e9:.3f}"
        assert float(stats["duration_s"]) < 1.0
        assert (stats["queue_messages"], stats["queue_bytes"]) == ("777", "12345678")
        assert stats["dropped_total"] == "0" and stats["blocked_s"] == "0.000"
        chunks += n_chunks
    st = rec.stats
    assert st.files == tuple(files)
    assert dict(st.written) == {t: total[t] for t in st.written}
    assert st.written[T.DIALOGUE] == 10 and st.written[T.LASER_SCAN] == 10
    assert st.bytes_written == sum(f.stat().st_size for f in files)
    assert st.chunks == chunks
    assert st.blocked_s == 0.0


def test_the_live_stats_count_the_open_file(tmp_path: Path) -> None:
    opts = RecorderOptions(clock=FixedLatency(), chunk_size=1, compression="none",
                           background_io=False)
    rec = Recorder(tmp_path / "one.mcap", options=opts)
    rec.open()
    try:
        for i in range(3):
            assert rec.write(T.DIALOGUE, _turn(i))
        deadline = time.monotonic() + 60  # only against a hang, not a timing bound
        while rec.stats.written.get(T.DIALOGUE, 0) < 3:
            assert time.monotonic() < deadline, "the writer did not drain its queue"
            time.sleep(0.002)
        live = rec.stats  # the file is still open: its bytes and chunks so far count
        assert dict(live.written) == {T.DIALOGUE: 3, T.DIALOGUE_LOG: 3}  # and its mirror
        assert live.bytes_written > 0 and live.chunks >= 1
    finally:
        final = rec.close()
    assert final.written[T.DIALOGUE] == 3
    assert final.bytes_written == (tmp_path / "one.mcap").stat().st_size


def test_skipped_topics_are_counted_per_topic(tmp_path: Path) -> None:
    opts = replace(RecorderOptions(clock=FixedLatency()), topics=frozenset({T.LASER_SCAN}))
    with Recorder(tmp_path / "f.mcap", options=opts) as rec:
        assert not rec.write(T.DIALOGUE, _turn(0))
        assert not rec.write(T.DIALOGUE, _turn(1))
    assert dict(rec.stats.skipped) == {T.DIALOGUE: 2}


def test_an_empty_recording_lasts_zero_seconds(tmp_path: Path) -> None:
    with Recorder(tmp_path / "e.mcap", options=RecorderOptions(clock=FixedLatency())):
        pass
    stats, per_topic, _times, _chunks = _file_facts(tmp_path / "e.mcap")
    assert stats["duration_s"] == "0.000" and stats["messages_total"] == "0"
    assert not per_topic
