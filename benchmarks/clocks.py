"""Clock estimation: capture-time errors of ``ClockSync`` per drift and delay model.

    .venv/bin/python benchmarks/clocks.py                  # 5 seeds of 60 s at 40 Hz
    .venv/bin/python benchmarks/clocks.py --seeds 2 --duration 30 --json clocks.json

For every delay model of :data:`recorder.live.synthclock.DELAY_MODELS` and every drift
(``--drifts``, ppm), synthetic sensors (offset 3.7 s; a clock jump of +2.5 s at half the
duration with ``--jump``) are synchronised by :class:`recorder.live.clocks.ClockSync`
with its defaults, and the absolute errors of the capture times on the recording clock
(estimated online, as written to a file) are reported as percentiles, over the samples
after the warm-up (``--warmup`` seconds after the start and after a jump). ``warm-up
1 ms`` is the time (after the start, or after the jump) from which every error stays
under 1 ms; ``covered``
the share of samples whose error is within the stored ``error_bound_ns`` + 0.1 ms.
Deterministic (seeded); the figures do not depend on the machine.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from recorder.live.clocks import ClockSync
from recorder.live.synthclock import DELAY_MODELS, SyntheticClock


def _run(delay: str, drift: float, seed: int, duration: float, rate: float,
         jump: bool) -> dict[str, np.ndarray]:
    clock = SyntheticClock(rate_hz=rate, drift_ppm=drift, delay=delay, seed=seed,
                           jump_at_s=duration / 2 if jump else None, jump_s=2.5)
    sync = ClockSync()
    t, err, bound = [], [], []
    jumps = 0
    for s in clock.samples(duration):
        capture, j = sync.observe(s.device_ns, s.arrival_ns)
        jumps += j is not None
        est = sync.estimate()
        t.append((s.true_ns - clock.start_ns) / 1e9)
        err.append(abs(capture - s.true_ns) / 1e6)
        bound.append(est.error_bound_ns / 1e6 if est is not None else 0.0)
    return {"t": np.array(t), "err": np.array(err), "bound": np.array(bound),
            "jumps": np.array([jumps])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="runs per case (default 5)")
    ap.add_argument("--duration", type=float, default=60.0, help="seconds per run (default 60)")
    ap.add_argument("--rate", type=float, default=40.0, help="sample rate, Hz (default 40)")
    ap.add_argument("--drifts", default="0,100,-100", help="ppm (default 0,100,-100)")
    ap.add_argument("--warmup", type=float, default=5.0,
                    help="seconds left out after the start and a jump (default 5)")
    ap.add_argument("--jump", action="store_true", help="a +2.5 s jump at half the duration")
    ap.add_argument("--json", type=Path, help="also write the rows to this file")
    args = ap.parse_args(argv)
    drifts = [float(d) for d in args.drifts.split(",")]
    rows = []
    print(f"{'delay':12} {'drift ppm':>9} {'p50 ms':>8} {'p90 ms':>8} {'p99 ms':>8} "
          f"{'max ms':>8} {'warm-up 1 ms':>13} {'covered':>8} {'jumps':>6}")
    for delay in DELAY_MODELS:
        for drift in drifts:
            errs, warm, cover, jumps = [], [], [], []
            for seed in range(args.seeds):
                r = _run(delay, drift, seed, args.duration, args.rate, args.jump)
                keep = r["t"] >= args.warmup
                if args.jump:
                    half = args.duration / 2
                    keep &= (r["t"] < half) | (r["t"] >= half + args.warmup)
                errs.append(r["err"][keep])
                cover.append(np.mean(r["err"][keep] <= r["bound"][keep] + 0.1))
                bad = r["t"][r["err"] >= 1.0]
                if args.jump:  # the time since the jump for errors after it
                    bad = np.where(bad >= args.duration / 2, bad - args.duration / 2, bad)
                warm.append(float(bad.max()) if bad.size else 0.0)
                jumps.append(int(r["jumps"][0]))
            e = np.concatenate(errs)
            p50, p90, p99 = np.percentile(e, [50, 90, 99])
            row = {"delay": delay, "drift_ppm": drift, "p50_ms": p50, "p90_ms": p90,
                   "p99_ms": p99, "max_ms": float(e.max()), "warmup_1ms_s": max(warm),
                   "covered": float(np.mean(cover)), "jumps": jumps}
            rows.append(row)
            print(f"{delay:12} {drift:9.0f} {p50:8.3f} {p90:8.3f} {p99:8.3f} {e.max():8.3f} "
                  f"{max(warm):12.2f}s {np.mean(cover):8.2f} {max(jumps):6d}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
