"""Fuzzing recovery and reading with damaged files: truncations, byte flips, lengths.

Each example damages one small synthetic recording (several chunks, uncompressed, lz4 or
zstd) in one way and checks the two promises of the reliability work:

- ``recover`` keeps every message of every chunk whose bytes are intact (byte for byte
  against the original), and never writes a message the original did not have;
- the checked reader either raises, or returns only messages of the original (with
  ``skip_damaged`` too); without damage to any chunk it returns them all.

80 examples by default (about 10 s); ``KEJIA_FUZZ_EXAMPLES=1500`` for a longer run.
"""

from __future__ import annotations

import functools
import io
import os
import struct
from collections import Counter
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from recorder import topics as T
from recorder.errors import RecorderError
from recorder.reading import read_messages
from recorder.recovery import NothingRecoveredError, recover
from recorder.samples import DialogueTurn, LaserScan
from recorder.writer import FixedLatency, Recorder, RecorderOptions

NS = 1_700_000_000_000_000_000
Key = tuple[str, int, int, int, bytes]


@functools.cache
def _original(compression: str) -> bytes:
    out = io.BytesIO()
    opts = RecorderOptions(clock=FixedLatency(), chunk_duration_s=0.25,
                           compression=compression)  # type: ignore[arg-type]
    rng = np.random.default_rng(7)
    with Recorder(out, options=opts) as rec:
        for i in range(60):
            t = NS + i * 25_000_000
            if i % 3 == 0:
                rec.write(T.DIALOGUE, DialogueTurn(t, "user", f"turn {i}: the drink", 0.5))
            ranges = rng.uniform(0.5, 4.0, 180).astype(np.float32)
            rec.write(T.LASER_SCAN, LaserScan(t, T.LASER_FRAME, -1.5, 0.0167, ranges,
                                              np.zeros(0, np.float32)))
    return out.getvalue()


def _messages(data: bytes) -> Counter[Key]:
    reader = make_reader(io.BytesIO(data))
    return Counter((c.topic, m.log_time, m.publish_time, m.sequence, bytes(m.data))
                   for _s, c, m in reader.iter_messages(log_time_order=False))


@functools.cache
def _chunks(compression: str) -> tuple[tuple[int, int, frozenset[Key]], ...]:
    """(offset, length, messages) of every chunk of the original."""
    data = _original(compression)
    reader = make_reader(io.BytesIO(data))
    summary = reader.get_summary()
    assert summary is not None
    topics = {cid: ch.topic for cid, ch in summary.channels.items()}
    out = []
    for ci in summary.chunk_indexes:
        msgs = frozenset(
            (topics[m.channel_id], m.log_time, m.publish_time, m.sequence, bytes(m.data))
            for m in _chunk_messages(data, ci))
        out.append((ci.chunk_start_offset, ci.chunk_length, msgs))
    return tuple(out)


def _chunk_messages(data: bytes, ci: object) -> list:  # type: ignore[type-arg]
    from mcap.records import Message

    from recorder.records import chunk_records, parse_record

    off, n = ci.chunk_start_offset, ci.chunk_length  # type: ignore[attr-defined]
    chunk = parse_record(data[off], memoryview(data)[off + 9: off + n])
    return [r for r in chunk_records(chunk) if isinstance(r, Message)]  # type: ignore[arg-type]


def _record_offsets(data: bytes) -> list[int]:
    """Offsets of every top-level record (data section and summary)."""
    out, pos = [], 8
    while pos + 9 <= len(data) - 8:
        out.append(pos)
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    return out


def _damage(data: bytes, kind: str, where: float, value: int) -> tuple[bytes, set[int]]:
    """The damaged bytes and the offsets that changed (a cut: every offset after it)."""
    buf = bytearray(data)
    if kind == "truncate":
        cut = 8 + int(where * (len(data) - 8))
        return bytes(buf[:cut]), set(range(cut, len(data)))
    if kind == "flip":
        pos = int(where * (len(data) - 1))
        buf[pos] ^= 1 << (value % 8)
        return bytes(buf), {pos}
    offsets = _record_offsets(data)
    pos = offsets[int(where * (len(offsets) - 1))]
    old = struct.unpack_from("<Q", data, pos + 1)[0]
    new = [old + 1, max(0, old - 1), old ^ (1 << (value % 64)), value][value % 4]
    struct.pack_into("<Q", buf, pos + 1, new)
    return bytes(buf), {pos + 1 + i for i in range(8) if buf[pos + 1 + i] != data[pos + 1 + i]}


def _intact(compression: str, changed: set[int], size: int) -> Counter[Key]:
    kept: Counter[Key] = Counter()
    for off, n, msgs in _chunks(compression):
        if off + n <= size and not any(off <= c < off + n for c in changed):
            kept.update(msgs)
    return kept


@pytest.mark.slow
@settings(max_examples=int(os.environ.get("KEJIA_FUZZ_EXAMPLES", "80")),
          deadline=timedelta(seconds=10),  # ~0.1 s each; a slow resync would show
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(compression=st.sampled_from(["none", "lz4", "zstd"]),
       kind=st.sampled_from(["truncate", "flip", "length"]),
       where=st.floats(0.0, 1.0), value=st.integers(0, 2**64 - 1))
def test_recover_keeps_every_intact_chunk_and_readers_never_return_changed_messages(
        tmp_path: Path, compression: str, kind: str, where: float, value: int) -> None:
    original = _original(compression)
    everything = _messages(original)
    damaged, changed = _damage(original, kind, where, value)
    path = tmp_path / "damaged.mcap"
    path.write_bytes(damaged)
    intact = _intact(compression, changed, len(damaged))

    # recovery: every message of every intact chunk, nothing that was not in the original
    out = tmp_path / "out.mcap"
    try:
        report = recover(path, out, salvage=kind == "truncate")
    except NothingRecoveredError:
        assert not intact
    except RecorderError as err:  # the magic itself destroyed: not an MCAP file any more
        assert "not an MCAP file" in str(err) and min(changed, default=99) < 8, err
    else:
        got = _messages(out.read_bytes())
        assert not intact - got, f"lost intact messages: {report.summary()}"
        assert not got - everything, "recovered a message the original did not have"
        if not changed:
            assert got == everything

    # the checked reader: an error, or only unchanged messages
    for skip in (False, True):
        try:
            read = Counter(
                (c.topic, m.log_time, m.publish_time, m.sequence, bytes(m.data))
                for _s, c, m in read_messages(damaged, path, skip_damaged=skip))
        except RecorderError:
            assert not skip or min(changed, default=99) < 8 or len(damaged) < 17
            continue
        assert not read - everything, f"the reader returned a changed message (skip={skip})"
        if skip:
            assert not intact - read, "the reader skipped an intact chunk"


@pytest.mark.parametrize("compression", ["none", "lz4", "zstd"])
def test_undamaged_file_reads_whole(compression: str, tmp_path: Path) -> None:
    data = _original(compression)
    read = Counter((c.topic, m.log_time, m.publish_time, m.sequence, bytes(m.data))
                   for _s, c, m in read_messages(data, tmp_path / "x.mcap"))
    assert read == _messages(data) and len(_chunks(compression)) >= 5
