"""One replay of one recording, end to end: open, run, write, digest.

:func:`replay_recording` is what ``kejia replay``, ``kejia demo``, the batch runners and
the pytest plugin call. It runs the engine with the three sinks, writes the derived MCAP
and the JSON summary where asked (through :func:`recorder.atomic.atomic_output`: a failure
never leaves half a file), and returns a :class:`ReplayRun` with the digest of the
outputs: ``sha256(sha256(derived MCAP) + sha256(summary))``, the same on every run,
at every rate and with any number of workers.

Damaged input: a file that cannot be read raises :class:`RecordingDamagedError` naming
the file and the byte offset of the damage (:mod:`recorder.reading` checks every CRC);
with ``recover=True`` the damaged parts are skipped, what is intact is replayed, and
what was skipped is listed in :attr:`ReplayRun.notes`.

Threads: a replay runs the native thread pools, the BLAS libraries (NumPy's, SciPy's and
the OpenBLAS inside OpenCV, which does recognition's descriptor products, through
``threadpoolctl``) and OpenCV's own (SIFT, morphology), on :data:`DEFAULT_THREADS` thread
each, and restores them after. Their work here is small and many: on the sample a second
thread saved about 0.1 s of the 0.8 s and cost 0.5 s of CPU spinning, and a batch of
``--jobs N`` already uses the cores. ``threads=None`` leaves the libraries' own defaults.
The outputs do not depend on it (the digest is the same).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from recorder.atomic import atomic_output
from replay.engine import ReplayConfig, ReplayResult, run_replay
from replay.errors import ReplayError
from replay.kbsource import KBSource, make_kb_source
from replay.player import recording_summary
from replay.reader import RecordingReadError, open_recording
from replay.sinks import DerivedMcapSink, RowSink, SinkContext, SummarySink

__all__ = ["DEFAULT_THREADS", "RecordingDamagedError", "ReplayRun", "replay_recording"]

DEFAULT_THREADS = 1
"""Threads of each native pool (BLAS, OpenCV) during a replay (see the module docstring)."""


@contextlib.contextmanager
def _native_threads(n: int | None) -> Iterator[None]:
    if n is None:
        yield
        return
    import cv2  # here, not at import time; before the BLAS cap, which sees loaded libraries

    before = cv2.getNumThreads()
    cv2.setNumThreads(n)
    try:
        with threadpool_limits(limits=n, user_api="blas"):
            yield
    finally:
        cv2.setNumThreads(before)


class RecordingDamagedError(RecordingReadError):
    """A recording file that is truncated or corrupt (names the file and the offset)."""


@dataclass(slots=True)
class ReplayRun:
    """The outputs of one replay: digest, summary, batch row, derived MCAP bytes."""

    recordings: tuple[str, ...]
    digest: str
    summary: dict[str, Any]
    row: dict[str, Any]
    derived: bytes
    result: ReplayResult
    timings: dict[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()


def _digest(derived: bytes, summary: bytes) -> str:
    inner = hashlib.sha256(derived).digest() + hashlib.sha256(summary).digest()
    return "sha256:" + hashlib.sha256(inner).hexdigest()


def _run(paths: Sequence[Path], config: ReplayConfig, tick: Callable[[int], None] | None,
         rate: float | None, source: KBSource | None, names: tuple[str, ...], recover: bool,
         notes: list[str], read_ahead: int, extra_sinks: Sequence[Any] = (),
         ) -> tuple[ReplayResult, bytes, bytes, dict[str, Any], dict[str, Any], float | None]:
    derived = io.BytesIO()
    mcap_sink, summary_sink, row_sink = DerivedMcapSink(derived), SummarySink(), RowSink()
    try:  # damage is met when the files are opened or while their messages are read
        with open_recording(*paths, skip_damaged=recover) as rec:
            summary = recording_summary(rec)
            result = run_replay(rec, config, sinks=(mcap_sink, summary_sink, row_sink,
                                                    *extra_sinks),
                                tick=tick, rate=rate, source=source, read_ahead=read_ahead)
            notes.extend(rec.warnings)
            notes.extend(rec.report.lines())
    except RecordingReadError as err:
        if recover or not any(p.is_file() for p in paths):
            raise
        raise RecordingDamagedError(f"{err}; with kejia replay: --skip-damaged") from err
    context = SinkContext(names, result.config, result, result.start_ns)
    mcap_sink.close(context)
    summary_bytes = summary_sink.close(context)
    row_sink.close(context)
    assert summary_sink.summary is not None
    span = None
    if summary is not None and summary.start_ns is not None and summary.end_ns is not None:
        span = (summary.end_ns - summary.start_ns) / 1e9
    return (result, derived.getvalue(), summary_bytes, summary_sink.summary, row_sink.row,
            span)


def replay_recording(paths: Sequence[str | os.PathLike[str]], config: ReplayConfig | None = None,
                     *, derived_path: str | os.PathLike[str] | None = None,
                     summary_path: str | os.PathLike[str] | None = None,
                     recover: bool = False, tick: Callable[[int], None] | None = None,
                     rate: float | None = None, source: KBSource | None = None,
                     workers: int = 1, sinks: Sequence[Any] = (),
                     threads: int | None = DEFAULT_THREADS) -> ReplayRun:
    """Replay the files of one recording (see the module docstring); ``workers`` 2 or
    more reads and decodes ahead on a second thread (the outputs are the same); ``sinks``
    also receive every output (e.g. :class:`replay.rerun_sink.RerunSink`);
    ``threads`` caps the native thread pools while it runs (``None``: no cap)."""
    cfg = config or ReplayConfig()
    files = [Path(p) for p in paths]
    if not files:
        raise ReplayError("no recording given")
    if threads is not None and threads < 1:
        raise ReplayError(f"threads must be >= 1 or None, not {threads}")
    names = tuple(p.name for p in files)
    notes: list[str] = []
    if source is None:  # made before the cap: it loads the native libraries the cap must see
        source = make_kb_source(cfg.kb_source, **dict(cfg.kb_source_options))
    t0 = time.perf_counter()
    with _native_threads(threads):
        result, derived, summary_bytes, summary, row, span = _run(
            files, cfg, tick, rate, source, names, recover, notes, 64 if workers > 1 else 0,
            sinks)
    elapsed = time.perf_counter() - t0
    digest = _digest(derived, summary_bytes)
    if derived_path is not None:
        with atomic_output(derived_path) as out:
            out.write(derived)
    if summary_path is not None:
        with atomic_output(summary_path) as out:
            out.write(summary_bytes)
    timings = {"wall_s": elapsed}
    if span:
        timings["recording_s"] = span
        timings["x_real_time"] = span / elapsed if elapsed > 0 else float("inf")
    return ReplayRun(names, digest, summary, row, derived, result, timings, tuple(notes))
