"""A live recording: several devices at once, one clock, gaps instead of failures.

:func:`record_live` runs every :class:`~recorder.live.device.Device` on a thread of its
own. A thread connects its device, reads it, and when the connection fails or stalls
(no reading for ``stall_s``) it reports the device down, closes the connection and
reconnects after a back-off (``backoff_s``, doubled per failure up to
``backoff_max_s``); it never stops the other devices. The main thread takes every
reading, synchronises its device stamp to the recording clock
(:class:`~recorder.live.clocks.ClockSync`, one per device), writes the sample with its
capture time on that clock (``publish_time``) and its arrival (``log_time``), and keeps
the gaps:

- a topic whose device went down, or that had no sample for ``stall_periods`` of its
  expected period (at least ``stall_s``), gets a ``gap_start`` event; its next sample
  closes the gap with a ``gap_end`` (the last sample before and the first after);
- clock jumps, connections and samples the recorder refused are events too.

Events go to ``/recorder/events`` and the clock estimates, every ``clock_every_s``, to
``/recorder/clock`` (:mod:`recorder.live.events`); ``recorder_stats`` gets the gaps per
topic and the final clock estimates. The recording clock is the wall clock at the start
advanced by the monotonic clock (:class:`RecordingClock`), so it never steps.
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import threading
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from recorder.errors import BadSampleError, ClockError, RecorderError
from recorder.live.clocks import ClockEstimate, ClockSync
from recorder.live.device import Device, DeviceError, Reading, Rejected, device_stall_s
from recorder.live.events import (
    CLOCK_TOPIC,
    EVENTS_TOPIC,
    LiveEvent,
    clock_message,
    live_topic_table,
)
from recorder.live.status import LiveStatus, TopicStatus
from recorder.options import RecorderOptions, RecordingStats
from recorder.writer import Recorder

__all__ = ["LiveOptions", "LiveResult", "RecordingClock", "record_live"]


class RecordingClock:
    """The recording clock: wall time at creation, advanced by the monotonic clock (ns)."""

    def __init__(self) -> None:
        self._wall0 = time.time_ns()
        self._mono0 = time.monotonic_ns()

    def __call__(self) -> int:
        return self._wall0 + time.monotonic_ns() - self._mono0


@dataclass(frozen=True, slots=True)
class LiveOptions:
    """Fault handling and reporting of a live recording (seconds unless said)."""

    stall_s: float = 2.0
    stall_periods: float = 10.0
    backoff_s: float = 0.1
    backoff_max_s: float = 5.0
    read_timeout_s: float = 0.05
    clock_every_s: float = 1.0
    status_every_s: float = 0.5
    rate_window_s: float = 2.0
    queue_readings: int = 4096
    clock_window_s: float = 30.0
    clock_warmup_s: float = 5.0
    clock_young_s: float = 2.0

    def __post_init__(self) -> None:
        for name in ("stall_s", "stall_periods", "backoff_s", "backoff_max_s",
                     "read_timeout_s", "clock_every_s", "status_every_s", "rate_window_s",
                     "clock_window_s", "clock_young_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise RecorderError(f"live option {name} must be a positive number, not "
                                    f"{value!r}")
        if self.queue_readings < 1:
            raise RecorderError(f"live option queue_readings must be >= 1, not "
                                f"{self.queue_readings}")


@dataclass(frozen=True, slots=True)
class LiveResult:
    """What a live recording wrote: the recorder's stats, every event, the gaps per topic
    (``gap_end`` events), the final clock estimates and the readings lost before the
    writer (``queue_dropped``) or refused by it (``rejected``)."""

    stats: RecordingStats
    events: tuple[LiveEvent, ...]
    gaps: Mapping[str, tuple[LiveEvent, ...]]
    clocks: Mapping[str, ClockEstimate]
    queue_dropped: Mapping[str, int]
    rejected: Mapping[str, int]
    stopped: str = ""

    def summary_lines(self) -> list[str]:
        """Gaps per topic, clocks, drops and refusals, for the end of a recording."""
        out = []
        total = sum(len(g) for g in self.gaps.values())
        out.append(f"gaps: {total}" + ("" if total else " (every topic complete)"))
        for topic, gaps in sorted(self.gaps.items()):
            length = sum(g.gap_s for g in gaps)
            out.append(f"  {topic}: {len(gaps)} gap{'s' if len(gaps) != 1 else ''}, "
                       f"{length:.2f} s")
            start = self.stats.start_ns or 0
            out += [f"    at {(g.since_ns - start) / 1e9:.2f} s for {g.gap_s:.2f} s"
                    + (f" ({g.reason})" if g.reason else "") for g in gaps]
        for name, est in sorted(self.clocks.items()):
            out.append(f"clock {name}: offset {est.offset_ns / 1e9:+.6f} s, drift "
                       f"{est.drift_ppm:+.1f} ppm, error bound {est.error_bound_ns / 1e6:.3f} ms"
                       f" ({est.samples} samples over {est.span_s:.1f} s"
                       f"{'' if est.warm else ', still warming up'}), "
                       f"{est.jumps} jump{'s' if est.jumps != 1 else ''}")
        for topic, n in sorted(self.queue_dropped.items()):
            out.append(f"dropped before the writer: {topic}: {n}")
        for topic, n in sorted(self.rejected.items()):
            out.append(f"refused (see /recorder/events): {topic}: {n}")
        return out


class _ArrivalClock:
    """The recorder's ``LogClock``: the log time set for the sample being written."""

    def __init__(self) -> None:
        self.current = 0

    def __call__(self, capture_ns: int) -> int:
        return self.current


@dataclass(slots=True)
class _Topic:
    source: str
    expected: float | None
    last_ns: int | None = None
    last_capture: int = 0
    received: int = 0
    gaps: int = 0
    gap: LiveEvent | None = None
    arrivals: deque[int] = field(default_factory=deque)


class _Runner(threading.Thread):
    """One device's thread: connect, read, report failures, reconnect with back-off."""

    def __init__(self, device: Device, post: Callable[[tuple[Any, ...]], None],
                 now: Callable[[], int], opts: LiveOptions, stop: threading.Event) -> None:
        super().__init__(name=f"kejia-live-{device.name}", daemon=True)
        self.device, self._post, self._now, self._opts, self._halt = device, post, now, opts, stop

    def run(self) -> None:
        opts, name = self._opts, self.device.name
        backoff = opts.backoff_s
        connected_before = down = False
        while not self._halt.is_set():
            try:
                conn = self.device.connect()
            except Exception as err:  # DeviceError, OSError, a source's own error
                if not down:
                    self._post(("down", name, f"cannot connect: {_why(err)}", self._now()))
                    down = True
                self._halt.wait(backoff)
                backoff = min(backoff * 2, opts.backoff_max_s)
                continue
            backoff = opts.backoff_s
            self._post(("up", name, "reconnected" if connected_before else "connected",
                        self._now()))
            connected_before, down = True, False
            try:
                self._read(conn)
            except (DeviceError, OSError) as err:
                self._post(("down", name, _why(err), self._now()))
                down = True
            except Exception as err:  # a broken adapter: reported, the others go on
                self._post(("down", name, f"failed: {err!r}", self._now()))
                down = True
            finally:
                with contextlib.suppress(Exception):
                    conn.close()
            if down and not self._halt.is_set():
                self._halt.wait(backoff)
                backoff = min(backoff * 2, opts.backoff_max_s)

    def _read(self, conn: Any) -> None:
        last = time.monotonic()
        stall = device_stall_s(self.device, self._opts.stall_s)
        while not self._halt.is_set():
            readings: Sequence[Reading | Rejected] = conn.read(self._opts.read_timeout_s)
            now = self._now()
            if readings:
                last = time.monotonic()
                for r in readings:
                    if isinstance(r, Rejected):
                        self._post(("rejected", self.device.name, r.topic, r.reason))
                    else:
                        self._post(("reading", self.device.name, r,
                                    r.arrival_ns if r.arrival_ns is not None else now))
            elif stall is not None and time.monotonic() - last > stall:
                raise DeviceError(f"stalled: no data for {stall:g} s")


def _why(err: BaseException) -> str:
    if isinstance(err, OSError) and err.strerror:
        return err.strerror.lower()
    return str(err) or type(err).__name__


class _Session:
    def __init__(self, devices: Sequence[Device], opts: LiveOptions,
                 now: Callable[[], int], on_event: Callable[[LiveEvent], None] | None) -> None:
        names = [d.name for d in devices]
        if len(set(names)) != len(names):
            raise RecorderError(f"device names must be unique, got {', '.join(names)}")
        self.opts, self.now, self.on_event = opts, now, on_event
        self.devices = list(devices)
        self.topics: dict[str, _Topic] = {}
        for d in devices:
            for topic, rate in d.expected.items():
                if topic in self.topics:
                    raise RecorderError(f"topic {topic} comes from two devices: "
                                        f"{self.topics[topic].source} and {d.name}")
                self.topics[topic] = _Topic(d.name, rate)
        self.syncs = {d.name: ClockSync(window_s=opts.clock_window_s,
                                        warmup_s=opts.clock_warmup_s,
                                        young_s=opts.clock_young_s) for d in devices}
        self.events: list[LiveEvent] = []
        self.queue: queue.Queue[tuple[Any, ...]] = queue.Queue(opts.queue_readings)
        self.queue_dropped: dict[str, int] = {}
        self.rejected: dict[str, int] = {}
        self.log = _ArrivalClock()
        self.last_log = 0
        self.last_event = 0
        self.rec: Recorder | None = None
        self._lock = threading.Lock()

    def post(self, item: tuple[Any, ...]) -> None:
        try:
            self.queue.put_nowait(item)
        except queue.Full:
            if item[0] == "reading":
                with self._lock:
                    self.queue_dropped[item[2].topic] = self.queue_dropped.get(
                        item[2].topic, 0) + 1
            else:  # events are never dropped: wait for room
                self.queue.put(item)

    # ------------------------------------------------------------------ writing
    def _write(self, topic: str, sample: Any, log_ns: int, capture_ns: int | None = None
               ) -> bool:
        assert self.rec is not None
        self.last_log = max(self.last_log, log_ns)
        self.log.current = self.last_log
        return self.rec.write(topic, sample, capture_ns)

    def event(self, ev: LiveEvent) -> None:
        ev = replace(ev, at_ns=max(ev.at_ns, self.last_event))
        self.last_event = ev.at_ns
        self.events.append(ev)
        self._write(EVENTS_TOPIC, ev.message(), ev.at_ns, ev.at_ns)
        if self.on_event is not None:
            self.on_event(ev)

    def handle(self, item: tuple[Any, ...]) -> None:
        kind, name = item[0], item[1]
        if kind == "reading":
            self._reading(name, item[2], int(item[3]))
        elif kind == "down":
            reason, at = item[2], int(item[3])
            self.event(LiveEvent(at, "disconnected", name, reason=reason))
            for topic, t in self.topics.items():
                if t.source == name and t.gap is None:
                    self._open_gap(topic, t, at, reason)
        elif kind == "rejected":
            self._reject(name, item[2], item[3])
        elif kind == "up":
            self.event(LiveEvent(int(item[3]), "connected", name, reason=item[2]))

    def _reading(self, name: str, r: Reading, arrival: int) -> None:
        t = self.topics.get(r.topic)
        if t is None or t.source != name:
            self._reject(name, r.topic, f"{name} sent {r.topic}, which it does not list")
            return
        jump = None
        if r.stamped:
            capture, jump = self.syncs[name].observe(int(r.sample.capture_ns), arrival,
                                                     r.topic)
        else:
            capture = arrival
        if jump is not None:
            self.event(LiveEvent(arrival, "clock_jump", name, reason=jump.reason,
                                 step_ns=jump.step_ns))
        capture = max(capture, t.last_capture, 0)
        if t.gap is not None:
            since, why = t.gap.since_ns, t.gap.reason
            t.gap = None
            self.event(LiveEvent(arrival, "gap_end", name, r.topic, why, since_ns=since,
                                 until_ns=arrival))
        try:
            self._write(r.topic, replace(r.sample, capture_ns=capture), arrival)  # type: ignore[type-var]
        except (BadSampleError, ClockError) as err:
            self._reject(name, r.topic, str(err))
            return
        t.last_capture = capture
        t.last_ns = arrival
        t.received += 1
        t.arrivals.append(arrival)

    def _reject(self, name: str, topic: str, why: str) -> None:
        self.rejected[topic] = self.rejected.get(topic, 0) + 1
        if self.rejected[topic] == 1:  # the first of each topic is reported
            self.event(LiveEvent(self.now(), "rejected", name, topic, reason=why))

    def _open_gap(self, topic: str, t: _Topic, at: int, reason: str) -> None:
        ev = LiveEvent(at, "gap_start", t.source, topic, reason,
                       since_ns=t.last_ns if t.last_ns is not None else self.start)
        t.gap = ev
        t.gaps += 1
        self.event(ev)

    def watchdog(self, now: int) -> None:
        for topic, t in self.topics.items():
            if t.gap is not None or t.expected is None or t.expected <= 0:
                continue
            limit = max(self.opts.stall_s, self.opts.stall_periods / t.expected)
            last = t.last_ns if t.last_ns is not None else self.start
            if now - last > limit * 1e9:
                self._open_gap(topic, t, now, f"stalled: no sample for {limit:.1f} s")

    def write_clocks(self, now: int) -> None:
        for name, sync in self.syncs.items():
            est = sync.estimate()
            if est is not None:
                self._write(CLOCK_TOPIC, clock_message(now, name, est), now, now)

    def close_gaps(self, now: int) -> None:
        for topic, t in self.topics.items():
            if t.gap is not None:
                self.event(LiveEvent(now, "gap_end", t.source, topic,
                                     f"{t.gap.reason}; the recording ended during the gap",
                                     since_ns=t.gap.since_ns, until_ns=now))
                t.gap = None

    def status(self, now: int, duration_s: float | None) -> LiveStatus:
        assert self.rec is not None
        stats = self.rec.stats
        window = self.opts.rate_window_s * 1e9
        rows = []
        for topic, t in self.topics.items():
            while t.arrivals and now - t.arrivals[0] > window:
                t.arrivals.popleft()
            span = min(window, now - self.start) / 1e9
            rate = len(t.arrivals) / span if span > 0 else 0.0
            dropped = stats.dropped.get(topic, 0) + self.queue_dropped.get(topic, 0)
            rows.append(TopicStatus(topic, t.source, rate, t.expected, t.received, dropped,
                                    t.gaps, t.gap is not None))
        clocks: dict[str, float | None] = {}
        for name, sync in self.syncs.items():
            est = sync.estimate()
            clocks[name] = None if est is None else est.error_bound_ns / 1e6
        return LiveStatus((now - self.start) / 1e9, duration_s, tuple(rows), clocks,
                          stats.bytes_written)

    def stats_extra(self) -> dict[str, str]:
        gaps = [e for e in self.events if e.kind == "gap_end"]
        out = {"gaps_total": str(len(gaps))}
        for topic in sorted({e.topic for e in gaps}):
            mine = [e for e in gaps if e.topic == topic]
            out[f"gaps:{topic}"] = str(len(mine))
            out[f"gap_s:{topic}"] = f"{sum(e.gap_s for e in mine):.3f}"
        for name, sync in sorted(self.syncs.items()):
            est = sync.estimate()
            if est is not None:
                out[f"clock:{name}"] = (f"offset_ns={est.offset_ns} drift_ppm={est.drift_ppm:.3f}"
                                        f" error_bound_ns={est.error_bound_ns} "
                                        f"jumps={est.jumps} samples={est.samples}")
        for topic, n in sorted(self.queue_dropped.items()):
            out[f"queue_dropped:{topic}"] = str(n)
        for topic, n in sorted(self.rejected.items()):
            out[f"rejected:{topic}"] = str(n)
        return out

    start = 0


def record_live(devices: Sequence[Device], path: str | os.PathLike[str],
                duration_s: float | None = None, options: RecorderOptions | None = None,
                live: LiveOptions | None = None, *, metadata: Mapping[str, str] | None = None,
                stop: threading.Event | None = None, now: Callable[[], int] | None = None,
                on_event: Callable[[LiveEvent], None] | None = None,
                on_status: Callable[[LiveStatus], None] | None = None,
                overwrite: bool = True, make_parents: bool = False) -> LiveResult:
    """Record ``devices`` into ``path`` for ``duration_s`` seconds of the recording clock
    (``None``: until ``stop`` is set or an interrupt). ``options`` are the recorder's
    (its ``clock`` and ``topic_table`` are replaced: log times are arrivals, and the
    live topics are added); ``on_event`` gets every event as it happens, ``on_status`` a
    :class:`LiveStatus` every ``status_every_s``. See the module for the rest."""
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0):
        raise RecorderError(f"duration must be a finite number of seconds > 0, not "
                            f"{duration_s!r}")
    if not devices:
        raise RecorderError("a live recording needs at least one device")
    opts = live or LiveOptions()
    clock = now or RecordingClock()
    session = _Session(devices, opts, clock, on_event)
    base = options or RecorderOptions()
    for topic, entry in session.topics.items():
        spec = base.topic_table.get(topic)
        if spec is None or spec.sample_type is None:
            known = ", ".join(n for n, s in base.topic_table.items() if s.sample_type)
            raise RecorderError(f"device {entry.source}: {topic!r} is not a recorded topic of "
                                f"the topic table (recorded: {known})")
    rec_opts = replace(base, clock=session.log, topic_table=live_topic_table(base.topic_table))
    meta = {**{k: v for d in devices for k, v in d.metadata.items()}, **dict(metadata or {})}
    if duration_s is not None:
        meta["duration_s"] = repr(float(duration_s))
    halt = threading.Event()
    stopped = ""
    with Recorder(Path(path), metadata=meta, options=rec_opts, overwrite=overwrite,
                  make_parents=make_parents, stats_extra=session.stats_extra) as rec:
        session.rec = rec
        session.start = start = clock()
        session.last_log = session.last_event = start
        runners = [_Runner(d, session.post, clock, opts, halt) for d in devices]
        for r in runners:
            r.start()
        next_clock = start + round(opts.clock_every_s * 1e9)
        next_status = start
        try:
            while True:
                t = clock()
                if (duration_s is not None and t - start >= duration_s * 1e9) or (
                        stop is not None and stop.is_set()):
                    break
                try:
                    session.handle(session.queue.get(timeout=0.02))
                    for _ in range(256):
                        session.handle(session.queue.get_nowait())
                except queue.Empty:
                    pass
                t = clock()
                session.watchdog(t)
                if t >= next_clock:
                    session.write_clocks(t)
                    next_clock = t + round(opts.clock_every_s * 1e9)
                if on_status is not None and t >= next_status:
                    on_status(session.status(t, duration_s))
                    next_status = t + round(opts.status_every_s * 1e9)
        except KeyboardInterrupt:
            stopped = "interrupted"
            raise
        finally:
            halt.set()
            for r in runners:
                r.join(timeout=5.0)
            with contextlib.suppress(queue.Empty):
                while True:  # what arrived before the stop is recorded
                    item = session.queue.get_nowait()
                    if item[0] == "reading":
                        session.handle(item)
            end = clock()
            session.close_gaps(end)
            session.write_clocks(end)
            if on_status is not None:
                on_status(session.status(end, duration_s))
    gaps: dict[str, list[LiveEvent]] = {}
    for e in session.events:
        if e.kind == "gap_end":
            gaps.setdefault(e.topic, []).append(e)
    clocks = {n: est for n, s in session.syncs.items() if (est := s.estimate()) is not None}
    return LiveResult(rec.stats, tuple(session.events),
                      {t: tuple(v) for t, v in gaps.items()}, clocks,
                      dict(session.queue_dropped), dict(session.rejected), stopped)
