"""Soak: recordings killed at random moments and recovered, the loss of each kill.

    .venv/bin/python benchmarks/soak.py                    # 10 recordings, sim table1
    .venv/bin/python benchmarks/soak.py --runs 3 --json soak.json

Each run starts a child process that records the simulated KeJia (table1, a new seed
per run; 4 frames per sensor pre-rendered and cycled, so that the source keeps up with
real time) at real-time pace (``recorder.record(..., realtime=True)``; the codecs of
``kejia record``'s defaults: JPEG colour, raw depth, zstd chunks of 1 s) and prints the
capture time of every sample the recorder has accepted. After a random delay
(``--min-s`` to ``--max-s``, seeded) the child is killed with SIGKILL,
``recorder.recover`` restores the file, and the loss is measured against what the
recorder had accepted: messages (of the sample topics; mirrors not counted) and seconds
of capture time after the last recovered message. The loss is the open chunk (up to
``chunk_duration_s``) plus whatever the writer had not yet written: on a machine whose
cores are busy elsewhere the writer falls behind and the loss grows with its backlog.
Recordings go to a temporary folder and are deleted.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

_RATES = "kinect=10,camera1394=5,laser=40,tf=10"


def child(path: str, seed: int, rates: str, frames: int = 4) -> None:
    """The recording process: prints ``capture_ns topic`` of every accepted sample."""
    from recorder import RecorderOptions, open_source, record
    from recorder.logformat import CodecOptions
    from recorder.options import FixedLatency

    source = open_source("sim", scene="table1", seed=seed, rates=rates).prerender(frames)

    class _Tell:
        metadata = source.metadata

        def samples(self, duration_s: float) -> Any:
            for topic, sample in source.samples(duration_s):
                yield topic, sample  # the recorder accepts it before asking for the next
                print(sample.capture_ns, topic, flush=True)

    opts = RecorderOptions(clock=FixedLatency(), codecs=CodecOptions(rgb="jpeg", depth="raw"))
    record(_Tell(), path, 3600.0, opts, realtime=True)


def one_run(folder: Path, index: int, seed: int, kill_after_s: float, rates: str
            ) -> dict[str, Any]:
    from mcap.reader import make_reader

    from recorder import recover
    from recorder.topics import TOPICS

    path = folder / f"soak_{index:02d}.mcap"
    proc = subprocess.Popen(
        [sys.executable, __file__, "--child", str(path), str(seed), rates], cwd=REPO,
        stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert proc.stdout is not None
    accepted: list[tuple[int, str]] = []
    start: float | None = None
    while True:
        line = proc.stdout.readline()
        if not line:
            break
        ns, topic = line.split()
        accepted.append((int(ns), topic))
        start = start if start is not None else time.monotonic()
        if time.monotonic() - start >= kill_after_s:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    size = path.stat().st_size
    t0 = time.perf_counter()
    report = recover(path, folder / f"soak_{index:02d}.recovered.mcap")
    recover_s = time.perf_counter() - t0
    with open(report.output, "rb") as f:
        kept = [(m.publish_time, c.topic) for _s, c, m in
                make_reader(f).iter_messages(log_time_order=False)
                if TOPICS.get(c.topic) is None or TOPICS[c.topic].mirror_of is None]
    last_accepted = max(ns for ns, _t in accepted)
    last_kept = max((ns for ns, _t in kept), default=accepted[0][0])
    return {
        "run": index, "seed": seed, "killed_after_s": round(kill_after_s, 3),
        "accepted": len(accepted), "recovered": len(kept),
        "lost_messages": len(accepted) - len(kept),
        "lost_capture_s": round((last_accepted - last_kept) / 1e9, 3),
        "file_bytes": size, "chunks": report.chunks, "salvaged": report.salvaged,
        "recover_s": round(recover_s, 3),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="recordings (default 10)")
    parser.add_argument("--min-s", type=float, default=2.0,
                        help="earliest kill, seconds after the first sample (default 2)")
    parser.add_argument("--max-s", type=float, default=8.0,
                        help="latest kill, seconds after the first sample (default 8)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the kill times")
    parser.add_argument("--rates", default=_RATES,
                        help=f"sensor rates of the simulator (default {_RATES})")
    parser.add_argument("--json", type=Path, help="also write the figures as JSON")
    parser.add_argument("--child", nargs=3, metavar=("PATH", "SEED", "RATES"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        child(args.child[0], int(args.child[1]), args.child[2])
        return 0
    rng = random.Random(args.seed)
    rows = []
    with tempfile.TemporaryDirectory(prefix="kejia-soak-") as tmp:
        for i in range(args.runs):
            row = one_run(Path(tmp), i, 100 + i, rng.uniform(args.min_s, args.max_s),
                          args.rates)
            rows.append(row)
            print(f"run {i}: killed after {row['killed_after_s']:.2f} s; accepted "
                  f"{row['accepted']}, recovered {row['recovered']} "
                  f"({row['salvaged']} salvaged), lost {row['lost_messages']} messages = "
                  f"{row['lost_capture_s']:.2f} s of capture time; "
                  f"{row['chunks']} chunk{'s' if row['chunks'] != 1 else ''}, "
                  f"recover {row['recover_s']:.2f} s", flush=True)
    lost = [r["lost_capture_s"] for r in rows]
    msgs = [r["lost_messages"] for r in rows]
    print(f"{len(rows)} kills: lost capture time mean {sum(lost) / len(lost):.2f} s, max "
          f"{max(lost):.2f} s; lost messages mean {sum(msgs) / len(msgs):.1f}, max {max(msgs)}")
    if args.json:
        args.json.write_text(json.dumps({"rates": args.rates, "runs": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
