"""Recording from a source: pull ``(topic, sample)`` pairs and write them to MCAP."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from recorder.errors import RecorderError
from recorder.options import RecorderOptions, RecordingStats
from recorder.sizes import SizeEstimate, SizeProbe
from recorder.sources import Source
from recorder.writer import Recorder

__all__ = ["REALTIME_TOLERANCE", "Progress", "realtime_note", "record", "validate_duration"]

REALTIME_TOLERANCE = 0.05
"""A real-time recording whose factor is below ``1 - REALTIME_TOLERANCE`` did not keep up."""


@dataclass(frozen=True, slots=True)
class Progress:
    """A progress report: capture time recorded so far and the counts.

    ``realtime_factor`` is the capture time recorded per second of wall time so far when
    the recording is paced to real time (``None`` otherwise).
    """

    elapsed_s: float
    duration_s: float
    received: int
    dropped: int
    bytes_written: int
    realtime_factor: float | None = None


def realtime_note(factor: float) -> str:
    """What a real-time factor means, in one line."""
    if factor >= 1 - REALTIME_TOLERANCE:
        return f"real time: kept up ({factor:.2f}x: capture time recorded per second of wall time)"
    return (f"real time: the source could not keep up: {factor:.2f} s of capture time per "
            f"second of wall time; the file holds the samples it produced (their rates are "
            f"the sensors' rates in capture time, but they arrived {1 / factor:.1f}x slower "
            "than live)")


def validate_duration(duration_s: float) -> float:
    """``duration_s`` as a float, or :class:`RecorderError` unless finite and positive."""
    try:
        value = float(duration_s)
    except (TypeError, ValueError) as err:
        raise RecorderError(f"duration must be a number of seconds, not {duration_s!r}") \
            from err
    if not math.isfinite(value) or value <= 0:
        raise RecorderError(f"duration must be a finite number of seconds > 0, not "
                            f"{duration_s!r}")
    return value


@dataclass(slots=True)
class _Pace:
    """Wall-clock pacing and what it achieved."""

    realtime: bool
    first_ns: int | None = None
    last_ns: int | None = None
    wall0: int = 0
    wall_last: int = 0
    stopped: str = ""
    requested_s: float = 0.0

    def factor(self) -> float | None:
        if not self.realtime or self.first_ns is None or self.last_ns is None:
            return None
        wall = (self.wall_last - self.wall0) / 1e9
        span = (self.last_ns - self.first_ns) / 1e9
        return span / wall if wall > 0 and span > 0 else None

    def recorded_s(self) -> float:
        if self.first_ns is None or self.last_ns is None:
            return 0.0
        return (self.last_ns - self.first_ns) / 1e9

    def stats_extra(self) -> dict[str, str]:
        """Keys added to ``recorder_stats``; none for a whole recording that was not paced
        (so that a simulated recording stays byte-identical)."""
        out: dict[str, str] = {}
        factor = self.factor()
        if factor is not None:
            out["realtime_factor"] = f"{factor:.3f}"
        if self.stopped:
            out["stopped"] = self.stopped
            out["requested_duration_s"] = repr(self.requested_s)
            out["recorded_duration_s"] = f"{self.recorded_s():.3f}"
        return out


def record(source: Source, path: str | os.PathLike[str], duration_s: float,
           options: RecorderOptions | None = None, *,
           metadata: Mapping[str, str] | None = None, realtime: bool = False,
           progress: Callable[[Progress], None] | None = None,
           progress_every_s: float = 0.5, overwrite: bool = True, make_parents: bool = False,
           on_size_estimate: Callable[[SizeEstimate], None] | None = None,
           wall_ns: Callable[[], int] = time.monotonic_ns,
           sleep: Callable[[float], None] = time.sleep) -> RecordingStats:
    """Record ``duration_s`` seconds of capture time from ``source`` into ``path``.

    Everything is validated before the output is opened. ``realtime`` paces the source
    to the wall clock (a sample is written no earlier than its capture time after the
    first sample); otherwise samples are written as fast as the source yields them.
    With ``realtime`` the capture time achieved per second of wall time is measured: a
    source slower than real time shows as a factor below 1 in the returned stats, the
    progress reports and the file's ``recorder_stats``. ``progress`` is called every
    ``progress_every_s`` of capture time and once at the end; ``on_size_estimate`` once,
    after the first second of capture time (:class:`~recorder.sizes.SizeProbe`). The
    source's metadata and ``metadata`` form the ``recording`` metadata record; a
    recording that stops early (interrupt, error) says so in ``recorder_stats``
    (``stopped``, ``requested_duration_s``, ``recorded_duration_s``).
    ``overwrite=False`` refuses an existing ``path``; ``make_parents`` creates its folder.
    ``wall_ns`` and ``sleep`` are the wall clock that pacing reads and waits on (the
    monotonic clock; tests inject their own).
    """
    duration_s = validate_duration(duration_s)
    if not (math.isfinite(progress_every_s) and progress_every_s > 0):
        raise RecorderError(f"progress_every_s must be > 0, not {progress_every_s!r}")
    opts = options or RecorderOptions()
    meta = {**dict(source.metadata), **dict(metadata or {}),
            "requested_duration_s": repr(duration_s)}
    pace = _Pace(realtime, requested_s=duration_s)
    probe = SizeProbe(opts) if on_size_estimate is not None else None
    next_report = 0.0
    received = 0
    with Recorder(Path(path), metadata=meta, options=opts, overwrite=overwrite,
                  make_parents=make_parents, stats_extra=pace.stats_extra) as rec:
        try:
            for topic, sample in source.samples(duration_s):
                capture = int(sample.capture_ns)
                if pace.first_ns is None:
                    pace.first_ns = capture
                    pace.wall0 = wall_ns()
                if realtime:
                    delay = (pace.wall0 + (capture - pace.first_ns)) - wall_ns()
                    if delay > 0:
                        sleep(delay / 1e9)
                if probe is not None and on_size_estimate is not None:
                    estimate = probe.add(topic, sample, capture)
                    if estimate is not None:
                        on_size_estimate(estimate)
                rec.write(topic, sample)
                pace.last_ns = capture
                pace.wall_last = wall_ns()
                received += 1
                elapsed = (capture - pace.first_ns) / 1e9
                if progress is not None and elapsed >= next_report:
                    next_report = elapsed + progress_every_s
                    snap = rec.stats
                    progress(Progress(elapsed, duration_s, received, snap.total_dropped,
                                      snap.bytes_written, pace.factor()))
        except KeyboardInterrupt:
            pace.stopped = "interrupted"
            raise
        except Exception as err:
            pace.stopped = f"error: {err}"
            raise
        if probe is not None and on_size_estimate is not None:
            estimate = probe.finish()
            if estimate is not None:
                on_size_estimate(estimate)
    stats = replace(rec.stats, realtime_factor=pace.factor(), stopped=pace.stopped)
    if progress is not None:
        span = ((stats.end_ns or 0) - (stats.start_ns or 0)) / 1e9
        progress(Progress(min(span, duration_s), duration_s, received, stats.total_dropped,
                          stats.bytes_written, pace.factor()))
    return stats
