"""Clock synchronisation of a live source to the recording clock, online.

Every sample of a live source has two times: its **device stamp** ``d`` (the sensor's or
its driver's clock) and its **arrival** ``a`` on the recording clock. The device clock
has an unknown offset and drift against the recording clock, and transport adds a delay
that is never negative but can be large and heavy-tailed (USB, a busy network, a
scheduler). The model is ``a = alpha + beta * d + delay`` with ``delay >= 0``; the
capture time on the recording clock is ``alpha + beta * d``.

:class:`ClockSync` estimates ``alpha`` and ``beta`` from one-way observations the way
TICSync's and the convex-hull estimators do: the line lies under every observation
``(d, a)`` and as close to them as possible, i.e. on the **lower convex hull** of the
points, on the edge that spans the middle of the window (the line that minimises the
summed delays subject to no delay being negative). It is robust to one-sided delay: a
late sample only lies further above the hull. Only the samples of the last
``window_s`` (device time) count, each ``bin_s`` of them reduced to its lowest point, so
slow drift changes are followed and the cost stays bounded (a hull of at most
``window_s / bin_s`` points).

Error bound: the estimate of the even bins and of the odd bins of the window are
compared at the latest stamp; their largest distance from the full estimate is stored as
``error_bound_ns`` (an empirical bound of how well the minimum delay is sampled, not a
guarantee; ``benchmarks/clocks.py`` measures how often it covers the true error).

A constant transport latency is indistinguishable from an offset with one-way timing:
the estimate is the capture time plus the *minimum* delay. A known latency is given as
``latency_ns`` and subtracted.

A hull edge steeper than ``max_drift_ppm`` (a backlog delivered faster than real time,
not a clock) is clamped to it.

Clock jumps (a device clock stepped by NTP, a device reset) are detected and the window
restarted, keeping the drift: a stamp that goes backwards within one stream (a topic:
stamps of several topics of one clock may interleave), ``jump_confirm`` consecutive
samples that would have been captured more than ``jump_threshold_s`` after they arrived
(a forward step; they wait out of the estimate until it is decided), or
``jump_confirm`` consecutive samples, over ``DEFAULT_YOUNG_S`` of device time, later
than ``late_jump_s`` against the estimate (a backward step of the device clock); the two
residual rules wait until the estimate spans ``young_s`` (2 s) of device time. A
backward step smaller
than both a sample period and ``late_jump_s`` looks like a delay and is not detected:
the capture times stay early by the step until the samples before it leave the window.
Each jump is
returned as a :class:`ClockJump`.

All times are integers in nanoseconds; internally, ``x = d - d0`` and
``y = a - d - (a0 - d0)`` relative to the first sample keep float64 precise at
sub-microsecond level for offsets of years and windows of hours.
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict, deque
from dataclasses import dataclass

from recorder.errors import RecorderError

__all__ = [
    "DEFAULT_BIN_S",
    "DEFAULT_JUMP_CONFIRM",
    "DEFAULT_JUMP_THRESHOLD_S",
    "DEFAULT_WINDOW_S",
    "ClockEstimate",
    "ClockJump",
    "ClockSync",
    "ClockSyncError",
]

DEFAULT_WINDOW_S = 30.0
"""Seconds of device time whose samples form the estimate."""
DEFAULT_BIN_S = 0.25
"""Seconds of device time reduced to their lowest observation."""
DEFAULT_JUMP_THRESHOLD_S = 0.05
"""A residual beyond this many seconds is a clock jump (negative at once, positive when it
persists for ``DEFAULT_JUMP_CONFIRM`` samples)."""
DEFAULT_JUMP_CONFIRM = 5
"""Consecutive late samples that confirm a backward jump of the device clock."""
DEFAULT_LATE_JUMP_S = 1.0
"""How late (seconds) ``DEFAULT_JUMP_CONFIRM`` samples in a row, spanning half a second
of device time, must be to count as a backward jump rather than a backlog."""
DEFAULT_RECENT = 256
"""Recent device stamps remembered: a sample with the stamp of a recent one (a depth
image and its colour image, transforms of one instant) gets the same capture time."""
DEFAULT_YOUNG_S = 2.0
"""An estimate whose samples span less device time than this is young: its line may
still be high by its few samples' delays, so no jump is detected from its residuals
(a stamp going backwards still is); a backward step needs this long to confirm."""
DEFAULT_MAX_DRIFT_PPM = 1000.0
"""The largest drift believed (crystal clocks drift by tens of ppm): a steeper hull edge
(e.g. a backlog published faster than real time) is clamped to it."""


class ClockSyncError(RecorderError):
    """Invalid clock synchronisation parameters."""


@dataclass(frozen=True, slots=True)
class ClockEstimate:
    """The device clock against the recording clock at one moment.

    ``capture = device_ns * (1 + drift_ppm * 1e-6) + offset_ns`` around ``device_ns``
    (the latest stamp): ``offset_ns`` is the recording time minus the device time there.
    ``error_bound_ns`` is the empirical bound (see the module), ``samples`` the samples
    used since the last jump, ``span_s`` the device time they cover, ``jumps`` the jumps
    detected so far; ``warm`` tells whether ``span_s`` reached the warm-up.
    """

    device_ns: int
    offset_ns: int
    drift_ppm: float
    error_bound_ns: int
    samples: int
    span_s: float
    jumps: int
    warm: bool


@dataclass(frozen=True, slots=True)
class ClockJump:
    """A step of the device clock detected at ``arrival_ns``: by about ``step_ns``
    (positive: the device clock jumped forward), ``reason`` says how it showed."""

    arrival_ns: int
    device_ns: int
    step_ns: int
    reason: str


@dataclass(frozen=True, slots=True)
class _Line:
    intercept: float  # y at x = 0
    slope: float      # dy/dx: beta - 1

    def at(self, x: float) -> float:
        return self.intercept + self.slope * x


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _lower_hull(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Andrew's monotone chain, lower part; ``points`` sorted by x."""
    hull: list[tuple[float, float]] = []
    for p in points:
        while len(hull) >= 2 and _cross(hull[-2], hull[-1], p) <= 0:
            hull.pop()
        hull.append(p)
    return hull


def _fit(points: list[tuple[float, float]], prior_slope: float) -> _Line | None:
    """The line under every point on the hull edge spanning the points' mean x;
    with one point, the line of ``prior_slope`` through it."""
    if not points:
        return None
    if len(points) == 1 or points[-1][0] <= points[0][0]:
        x, y = min(points, key=lambda p: p[1] - prior_slope * p[0])
        return _Line(y - prior_slope * x, prior_slope)
    hull = _lower_hull(points)
    mean_x = sum(p[0] for p in points) / len(points)
    for a, b in itertools.pairwise(hull):
        if b[0] >= mean_x:
            slope = (b[1] - a[1]) / (b[0] - a[0])
            return _Line(a[1] - slope * a[0], slope)
    a, b = hull[-2], hull[-1]  # pragma: no cover - mean_x <= the last x
    slope = (b[1] - a[1]) / (b[0] - a[0])
    return _Line(a[1] - slope * a[0], slope)


class ClockSync:
    """Online offset and drift of one device clock (see the module).

    :meth:`observe` takes a sample's device stamp and arrival time and returns its
    capture time on the recording clock, estimated from what was observed up to then
    (never later than its arrival). ``warmup_s`` is the device time after which an
    estimate counts as warm (:attr:`ClockEstimate.warm`); before that the estimate is
    still used, with the drift of the previous segment (after a jump) or none.
    """

    def __init__(self, *, window_s: float = DEFAULT_WINDOW_S, bin_s: float = DEFAULT_BIN_S,
                 jump_threshold_s: float = DEFAULT_JUMP_THRESHOLD_S,
                 jump_confirm: int = DEFAULT_JUMP_CONFIRM, warmup_s: float = 10.0,
                 latency_ns: int = 0, max_drift_ppm: float = DEFAULT_MAX_DRIFT_PPM,
                 late_jump_s: float = DEFAULT_LATE_JUMP_S,
                 young_s: float = DEFAULT_YOUNG_S) -> None:
        for name, value in (("window_s", window_s), ("bin_s", bin_s),
                            ("jump_threshold_s", jump_threshold_s),
                            ("late_jump_s", late_jump_s), ("young_s", young_s)):
            if not (math.isfinite(value) and value > 0):
                raise ClockSyncError(f"clock {name} must be a positive number of seconds, "
                                     f"not {value!r}")
        if bin_s * 4 > window_s:
            raise ClockSyncError(f"clock window_s ({window_s}) must hold at least 4 bins of "
                                 f"bin_s ({bin_s})")
        if not (math.isfinite(max_drift_ppm) and max_drift_ppm >= 0):
            raise ClockSyncError(f"clock max_drift_ppm must be >= 0, not {max_drift_ppm!r}")
        if jump_confirm < 1:
            raise ClockSyncError(f"clock jump_confirm must be >= 1, not {jump_confirm}")
        if not (math.isfinite(warmup_s) and warmup_s >= 0):
            raise ClockSyncError(f"clock warmup_s must be >= 0 seconds, not {warmup_s!r}")
        self._window = window_s * 1e9
        self._bin = bin_s * 1e9
        self._jump = jump_threshold_s * 1e9
        self._late_jump = late_jump_s * 1e9
        self._young = young_s * 1e9
        self._recent: OrderedDict[int, int] = OrderedDict()
        self._confirm = jump_confirm
        self._warmup = warmup_s * 1e9
        self._latency = int(latency_ns)
        self._max_slope = max_drift_ppm * 1e-6
        self._ref: tuple[int, int] | None = None  # (d0, a0 - d0)
        self._bins: deque[tuple[int, tuple[float, float]]] = deque()  # (bin index, lowest)
        self._line: _Line | None = None
        self._bound = 0.0
        self._prior_slope = 0.0
        self._last_d: int | None = None
        self._last_by: dict[str, int] = {}
        self._early: list[tuple[int, int]] = []
        self._first_x = 0.0
        self._late: list[tuple[int, int]] = []
        self._samples = 0
        self._jumps = 0

    # ------------------------------------------------------------------ observing
    def observe(self, device_ns: int, arrival_ns: int, stream: str = ""
                ) -> tuple[int, ClockJump | None]:
        """The capture time of a sample on the recording clock, and the jump it revealed
        (``None`` usually). ``stream`` names the sample's series (a topic): stamps may
        interleave across the streams of one clock, never go backwards within one. A
        stamp seen among the last ``DEFAULT_RECENT`` gets the capture time it got then,
        so that samples of one instant stay of one instant."""
        device_ns, arrival_ns = int(device_ns), int(arrival_ns)
        if self._ref is None:
            self._restart(device_ns, arrival_ns)
        jump = self._check_jump(device_ns, arrival_ns, stream)
        if jump is not None:
            pending = self._early or [(device_ns, arrival_ns)]
            self._restart(*pending[0])
            for d, a in pending:
                self._add(*self._xy(d, a))
                self._samples += 1
            self._early = []
        elif not self._early or self._early[-1] != (device_ns, arrival_ns):
            for d, a in self._early:  # not a jump after all: the line was high
                self._add(*self._xy(d, a))
                self._samples += 1
            self._early = []
            self._add(*self._xy(device_ns, arrival_ns))
            self._samples += 1
        self._last_by[stream] = device_ns
        self._last_d = device_ns if self._last_d is None else max(self._last_d, device_ns)
        capture = self._recent.get(device_ns) if jump is None else None
        if capture is None:
            capture = self._capture(device_ns, arrival_ns)
            self._recent[device_ns] = capture
            if len(self._recent) > DEFAULT_RECENT:
                self._recent.popitem(last=False)
        return capture, jump

    def capture_ns(self, device_ns: int, arrival_ns: int | None = None) -> int:
        """The capture time of ``device_ns`` under the current estimate (not later than
        ``arrival_ns`` when given)."""
        if self._ref is None or self._line is None:
            raise ClockSyncError("no clock estimate yet: observe a sample first")
        return self._capture(int(device_ns), arrival_ns)

    def _capture(self, device_ns: int, arrival_ns: int | None) -> int:
        assert self._ref is not None and self._line is not None
        d0, base = self._ref
        x = float(device_ns - d0)
        value = device_ns + base + round(self._line.at(x)) - self._latency
        return min(value, arrival_ns) if arrival_ns is not None else value

    def _xy(self, device_ns: int, arrival_ns: int) -> tuple[float, float]:
        assert self._ref is not None
        d0, base = self._ref
        return float(device_ns - d0), float(arrival_ns - device_ns - base)

    def _check_jump(self, device_ns: int, arrival_ns: int, stream: str
                    ) -> ClockJump | None:
        if self._line is None:
            return None
        x, y = self._xy(device_ns, arrival_ns)
        residual = y - self._line.at(x)
        last = self._last_by.get(stream)
        if last is not None and device_ns < last:
            self._early = []
            return self._jumped(device_ns, arrival_ns, residual,
                                f"device stamp went backwards{' on ' + stream if stream else ''}")
        span = (self._bins[-1][1][0] - self._bins[0][1][0]) if self._bins else 0.0
        if self._samples < self._confirm or span < self._young:
            return None  # a young estimate may still be high by its samples' delays
        if residual < -self._jump:  # captured after it arrived: maybe a forward step
            self._early.append((device_ns, arrival_ns))
            if len(self._early) < self._confirm:
                return None
            d0, a0 = self._early[0]
            first = self._xy(d0, a0)
            step = first[1] - self._line.at(first[0])
            return self._jumped(d0, a0, step, f"{len(self._early)} samples captured over "
                                f"{-step / 1e6:.0f} ms after they arrived")
        if residual > self._late_jump:
            self._late.append((device_ns, arrival_ns))
            if (len(self._late) >= self._confirm
                    and device_ns - self._late[0][0] >= self._young):
                return self._jumped(device_ns, arrival_ns, residual,
                                    f"{len(self._late)} samples in a row over "
                                    f"{self._late_jump / 1e9:g} s late")
        else:
            self._late.clear()
        return None

    def _jumped(self, device_ns: int, arrival_ns: int, residual: float,
                reason: str) -> ClockJump:
        self._jumps += 1
        self._late.clear()
        # a device clock stepped forward by J makes the residual -J (minus the delay)
        return ClockJump(arrival_ns, device_ns, round(-residual), reason)

    def _restart(self, device_ns: int, arrival_ns: int) -> None:
        if self._line is not None:
            self._prior_slope = self._line.slope
        self._last_by.clear()
        self._last_d = None
        self._recent.clear()
        self._ref = (device_ns, arrival_ns - device_ns)
        self._bins.clear()
        self._line = None
        self._bound = 0.0
        self._samples = 0
        self._first_x = 0.0

    def _add(self, x: float, y: float) -> None:
        index = math.floor(x / self._bin)
        if self._bins and self._bins[-1][0] == index:
            if y < self._bins[-1][1][1]:
                self._bins[-1] = (index, (x, y))
                if len(self._bins) < 8:  # young: every lower point counts at once
                    self._refit()
        else:
            if self._bins and index < self._bins[-1][0]:  # pragma: no cover - jump checked
                self._bins.clear()
            self._bins.append((index, (x, y)))
            while self._bins and (x - self._bins[0][1][0]) > self._window:
                self._bins.popleft()
            self._refit()
        if self._samples == 0:
            self._first_x = x

    def _refit(self) -> None:
        points = [p for _, p in self._bins]
        warm_span = points[-1][0] - points[0][0] if points else 0.0
        # before two bins span a quarter of the warm-up, the prior drift is safer
        prior = warm_span < max(self._bin * 4, self._warmup / 4)
        line = _fit(points, self._prior_slope) if not prior else _fit_prior(
            points, self._prior_slope)
        if line is not None and abs(line.slope) > self._max_slope:
            line = _fit_prior(points, math.copysign(self._max_slope, line.slope))
        self._line = line
        if line is None or len(points) < 4 or prior:
            self._bound = 0.0 if line is None else self._bound
            return
        last = points[-1][0]
        est = line.at(last)
        spread = 0.0
        for half in (points[0::2], points[1::2]):
            other = _fit(half, line.slope)
            if other is not None:
                spread = max(spread, abs(other.at(last) - est))
        self._bound = spread

    # ------------------------------------------------------------------ reporting
    def estimate(self) -> ClockEstimate | None:
        """The current estimate (``None`` before the first sample)."""
        if self._ref is None or self._line is None or self._last_d is None:
            return None
        d0, base = self._ref
        x = float(self._last_d - d0)
        offset = base + round(self._line.at(x)) - self._latency
        span = (self._bins[-1][1][0] - self._bins[0][1][0]) if self._bins else 0.0
        since = x - self._first_x
        drift = (1.0 / (1.0 + self._line.slope) - 1.0) * 1e6  # device rate - 1, in ppm
        return ClockEstimate(self._last_d, offset, drift, round(self._bound),
                             self._samples, since / 1e9, self._jumps,
                             span >= min(self._warmup, self._window - self._bin))

    @property
    def jumps(self) -> int:
        return self._jumps


def _fit_prior(points: list[tuple[float, float]], slope: float) -> _Line | None:
    """The line of a known ``slope`` under every point, touching the lowest."""
    if not points:
        return None
    x, y = min(points, key=lambda p: p[1] - slope * p[0])
    return _Line(y - slope * x, slope)
