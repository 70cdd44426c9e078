"""Synthetic device clocks: the truth that tests and ``benchmarks/clocks.py`` measure
:class:`~recorder.live.clocks.ClockSync` against.

A sensor captures at ``rate_hz`` (recording clock, with a little capture jitter); its
device clock reads ``offset_s + t * (1 + drift_ppm * 1e-6)``, optionally stepped by
``jump_s`` at ``jump_at_s``; each sample arrives after a delay drawn from a named delay
model (:data:`DELAY_MODELS`), never negative. Everything is drawn from
``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

__all__ = ["DELAY_MODELS", "SyntheticClock", "SyntheticSample"]


def _exponential(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.exponential(1e-3, n)  # mean 1 ms


def _lognormal(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.lognormal(np.log(2e-3), 1.0, n)  # median 2 ms, heavy right tail


def _pareto(rng: np.random.Generator, n: int) -> np.ndarray:
    # a Pareto tail (alpha 1.5: infinite variance) of scale 0.5 ms, from 0
    return 0.5e-3 * rng.pareto(1.5, n)


def _bursty(rng: np.random.Generator, n: int) -> np.ndarray:
    # mostly 0-2 ms, 10 % of the samples stuck behind a 20-200 ms stall
    base = rng.uniform(0.0, 2e-3, n)
    stall = rng.random(n) < 0.1
    return base + stall * rng.uniform(20e-3, 200e-3, n)


DELAY_MODELS: dict[str, Callable[[np.random.Generator, int], np.ndarray]] = {
    "exponential": _exponential,
    "lognormal": _lognormal,
    "pareto": _pareto,
    "bursty": _bursty,
}
"""Delay model name -> ``(rng, n) -> delays in seconds`` (all >= 0, density near 0)."""


@dataclass(frozen=True, slots=True)
class SyntheticSample:
    """One sample: its true capture time, device stamp and arrival, all in ns."""

    true_ns: int
    device_ns: int
    arrival_ns: int


@dataclass(frozen=True, slots=True)
class SyntheticClock:
    """A sensor's clock and transport (see the module)."""

    rate_hz: float = 40.0
    offset_s: float = 3.7
    drift_ppm: float = 100.0
    delay: str = "lognormal"
    jump_at_s: float | None = None
    jump_s: float = 0.0
    start_ns: int = 1_700_000_000_000_000_000
    seed: int = 0

    def samples(self, duration_s: float) -> Iterator[SyntheticSample]:
        rng = np.random.default_rng(self.seed)
        n = int(duration_s * self.rate_hz)
        t = np.arange(n) / self.rate_hz + rng.uniform(0, 1e-4, n)  # seconds since start
        device = self.offset_s + t * (1 + self.drift_ppm * 1e-6)
        if self.jump_at_s is not None:
            device = device + np.where(t >= self.jump_at_s, self.jump_s, 0.0)
        arrival = t + DELAY_MODELS[self.delay](rng, n)
        for k in range(n):
            yield SyntheticSample(self.start_ns + round(t[k] * 1e9),
                                  self.start_ns + round(device[k] * 1e9),
                                  self.start_ns + round(arrival[k] * 1e9))
