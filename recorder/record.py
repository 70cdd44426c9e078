"""Recording from a source: pull ``(topic, sample)`` pairs and write them to MCAP."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from recorder.sources import Source
from recorder.writer import Recorder, RecorderOptions, RecordingStats

__all__ = ["Progress", "record"]


@dataclass(frozen=True, slots=True)
class Progress:
    """A progress report: capture time recorded so far and the counts."""

    elapsed_s: float
    duration_s: float
    received: int
    dropped: int
    bytes_written: int


def record(source: Source, path: str | os.PathLike[str], duration_s: float,
           options: RecorderOptions | None = None, *,
           metadata: Mapping[str, str] | None = None, realtime: bool = False,
           progress: Callable[[Progress], None] | None = None,
           progress_every_s: float = 0.5) -> RecordingStats:
    """Record ``duration_s`` seconds of capture time from ``source`` into ``path``.

    ``realtime`` paces the source to the wall clock (a sample is written no earlier
    than its capture time after the first sample); otherwise samples are written as
    fast as the source yields them. ``progress`` is called every ``progress_every_s``
    of capture time and once at the end. The source's metadata and ``metadata`` form
    the ``recording`` metadata record. Returns the recorder's statistics.
    """
    meta = {**dict(source.metadata), **dict(metadata or {}),
            "duration_s": repr(float(duration_s))}
    first_ns: int | None = None
    wall0 = 0
    next_report = 0.0
    received = 0
    with Recorder(path, metadata=meta, options=options) as rec:
        for topic, sample in source.samples(duration_s):
            capture = int(sample.capture_ns)
            if first_ns is None:
                first_ns = capture
                wall0 = time.monotonic_ns()
            if realtime:
                delay = (wall0 + (capture - first_ns)) - time.monotonic_ns()
                if delay > 0:
                    time.sleep(delay / 1e9)
            rec.write(topic, sample)
            received += 1
            elapsed = (capture - first_ns) / 1e9
            if progress is not None and elapsed >= next_report:
                next_report = elapsed + progress_every_s
                snap = rec.stats
                progress(Progress(elapsed, duration_s, received, snap.total_dropped,
                                  snap.bytes_written))
    stats = rec.stats
    if progress is not None:
        span = ((stats.end_ns or 0) - (stats.start_ns or 0)) / 1e9
        progress(Progress(min(span, duration_s), duration_s, received, stats.total_dropped,
                          stats.bytes_written))
    return stats
