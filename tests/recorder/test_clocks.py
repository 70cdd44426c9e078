"""ClockSync against synthetic device clocks: offsets of seconds, 100 ppm drift,
heavy-tailed one-sided delays and a clock jump (recorder.live.synthclock)."""

from __future__ import annotations

import numpy as np
import pytest

from recorder.live.clocks import ClockSync, ClockSyncError
from recorder.live.synthclock import DELAY_MODELS, SyntheticClock

WARMUP_S = 5.0  # docs/recording.md: the documented warm-up, after the start and a jump


def _run(clock: SyntheticClock, duration_s: float) -> tuple[np.ndarray, list, ClockSync]:
    sync = ClockSync()
    rows, jumps = [], []
    for s in clock.samples(duration_s):
        capture, jump = sync.observe(s.device_ns, s.arrival_ns)
        if jump is not None:
            jumps.append(jump)
        rows.append(((s.true_ns - clock.start_ns) / 1e9, (capture - s.true_ns) / 1e6))
    return np.array(rows), jumps, sync


@pytest.mark.parametrize(("delay", "drift_ppm"), [
    (name, 100.0 if i % 2 == 0 else -100.0) for i, name in enumerate(sorted(DELAY_MODELS))])
def test_capture_times_within_1ms_after_warmup(delay: str, drift_ppm: float) -> None:
    clock = SyntheticClock(offset_s=-4.2, drift_ppm=drift_ppm, delay=delay, seed=3)
    errors, jumps, sync = _run(clock, 20.0)
    assert not jumps
    after = errors[errors[:, 0] >= WARMUP_S, 1]
    assert np.abs(after).max() < 1.0, (delay, np.abs(after).max())
    est = sync.estimate()
    assert est is not None and est.warm
    assert est.drift_ppm == pytest.approx(drift_ppm, abs=10.0)
    # the offset at the latest stamp: recording time minus device time there
    assert abs(est.offset_ns - (4.2e9 - drift_ppm * 1e-6 * 20e9)) < 2e6


@pytest.mark.parametrize("step_s", [2.5, -1.5, 0.2])
def test_clock_jump_detected_and_recovered(step_s: float) -> None:
    clock = SyntheticClock(offset_s=7.0, drift_ppm=100.0, delay="pareto", jump_at_s=12.0,
                           jump_s=step_s, seed=5)
    errors, jumps, sync = _run(clock, 24.0)
    assert len(jumps) == 1
    jump = jumps[0]
    assert abs((jump.arrival_ns - clock.start_ns) / 1e9 - 12.0) < 0.2
    assert jump.step_ns == pytest.approx(step_s * 1e9, abs=5e6)
    assert sync.estimate() is not None and sync.estimate().jumps == 1  # type: ignore[union-attr]
    settled = (errors[:, 0] >= WARMUP_S) & ((errors[:, 0] < 12.0)
                                           | (errors[:, 0] >= 12.0 + WARMUP_S))
    assert np.abs(errors[settled, 1]).max() < 1.0


def test_capture_never_after_arrival_and_latency_subtracted() -> None:
    clock = SyntheticClock(delay="exponential", seed=1)
    sync = ClockSync(latency_ns=2_000_000)
    for s in clock.samples(6.0):
        capture, _ = sync.observe(s.device_ns, s.arrival_ns + 2_000_000)
        assert capture <= s.arrival_ns + 2_000_000
    assert abs(capture - s.true_ns) < 1_000_000


def test_bad_parameters_name_the_field() -> None:
    with pytest.raises(ClockSyncError, match="window_s"):
        ClockSync(window_s=0)
    with pytest.raises(ClockSyncError, match="bins"):
        ClockSync(window_s=0.5, bin_s=0.25)
