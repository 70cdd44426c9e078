"""Replay benchmark: reading + decoding + synchronisation, the full pipeline, perception rate.

    .venv/bin/python benchmarks/replay.py                      # parts 1 and 2 on the sample
    .venv/bin/python benchmarks/replay.py --full-rate 60       # and part 3 (records 60 s first)
    .venv/bin/python benchmarks/replay.py --full-rate-file long.mcap --json out.json

1. Read + decode + sync: :func:`replay.open_recording` (every chunk CRC-checked, messages
   decoded into samples) feeding the :class:`replay.Synchroniser`, against the bare
   ``mcap`` reader (``iter_decoded_messages`` with ``mcap-protobuf-support``) decoding the
   same messages of the sample's sensor topics to the same arrays (``cv2.imdecode`` of
   compressed images, ``numpy.frombuffer`` of raw ones): the ratio of the bare reader's
   time to ours (goal: at least 0.8), best of ``--repeat`` interleaved runs. Our reader
   decodes compressed images lazily (when a stage reads their pixels), so here every
   image's pixels are read, to compare the same work.
2. The full pipeline on the sample (:func:`replay.replay_recording`: KB source, parser,
   grounding, dialogue, planner, the three sinks) as times real time, with the
   ground-truth KB and with perception (default schedule: at each user turn, perceiving a
   changed scene), with 1 worker and with 2 (decoding ahead), best of ``--repeat`` (goal:
   at least 5x); also the process's CPU time (all threads), which other jobs on a shared
   machine inflate much less than the wall time.
3. ``--full-rate S``: a full-rate recording of S seconds of the simulated KeJia (Kinect
   30 Hz, 1394 camera 15 Hz, laser 40 Hz; recorded first into a temporary folder, or
   ``--full-rate-file``) replayed with perception on every Kinect frame
   (``--schedule every``), times real time with 1 worker and with 2 (decoding ahead on a
   second thread); both runs must give the same digest.
4. ``--rerun``: the cost of ``kejia replay --rerun OUT.rrd`` on the sample (the sensors,
   the replay's outputs and, with perception, its frames logged to a rerun file:
   :func:`replay.rerun_view.rerun_log`) against the same replay without it, for both KB
   sources: wall and CPU time (all threads), best of ``--repeat`` interleaved runs (goal:
   at most 30 % more); ``--rerun-only`` runs it alone.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

SAMPLE = REPO / "recordings" / "table1.mcap"


def _sync_topics() -> list[str]:
    from replay.sync import SYNC_TOPICS

    return sorted(SYNC_TOPICS)


def _ours(path: Path) -> tuple[float, int]:
    from replay import Synchroniser, open_recording

    t0 = time.perf_counter()
    n = 0
    sync = Synchroniser()
    with open_recording(path) as rec:
        for msg in rec.messages(_sync_topics()):
            n += 1
            pixels = getattr(msg.sample, "data", None)  # decode (lazy images) like the bare
            del pixels
            for _ in sync.feed(msg):
                pass
    for _ in sync.finish():
        pass
    return time.perf_counter() - t0, n


def _bare(path: Path) -> tuple[float, int]:
    import cv2
    import numpy as np
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    t0 = time.perf_counter()
    n = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, _channel, _message, decoded in reader.iter_decoded_messages(
                topics=_sync_topics(), log_time_order=True):
            n += 1
            if schema is not None and schema.name == "foxglove.CompressedImage":
                img = cv2.imdecode(np.frombuffer(decoded.data, np.uint8), cv2.IMREAD_UNCHANGED)
                if img is not None and img.ndim == 3:
                    cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
            elif schema is not None and schema.name == "foxglove.RawImage":
                np.frombuffer(decoded.data, np.uint8).copy()
    return time.perf_counter() - t0, n


def part1(path: Path, repeat: int) -> dict[str, Any]:
    ours, bare = [], []
    n_ours = n_bare = 0
    for _ in range(repeat):
        t, n_ours = _ours(path)
        ours.append(t)
        t, n_bare = _bare(path)
        bare.append(t)
    assert n_ours == n_bare, (n_ours, n_bare)
    return {"messages": n_ours, "ours_s": min(ours), "bare_mcap_s": min(bare),
            "ratio": min(bare) / min(ours)}


def _pipeline(path: Path, kb: str, repeat: int, schedule: str = "turn",
              workers: int = 1) -> dict[str, Any]:
    from replay import ReplayConfig, replay_recording

    best: float | None = None
    cpu = float("inf")
    digest = ""
    span = 0.0
    for _ in range(repeat):
        c0 = time.process_time()
        run = replay_recording([path], ReplayConfig(kb_source=kb, schedule=schedule),
                               workers=workers)
        cpu = min(cpu, time.process_time() - c0)
        wall = run.timings["wall_s"]
        span = run.timings.get("recording_s", 0.0)
        best = wall if best is None else min(best, wall)
        digest = run.digest
    assert best is not None
    return {"kb": kb, "schedule": schedule, "workers": workers, "recording_s": span,
            "wall_s": best, "x_real_time": span / best, "cpu_s": cpu,
            "x_real_time_cpu": span / cpu if cpu > 0 else float("inf"), "digest": digest}


def part3(seconds: float | None, file: Path | None) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="kejia-bench-") as tmp:
        path = file
        record_s = None
        if path is None:
            from recorder import FixedLatency, RecorderOptions, open_source, record

            path = Path(tmp) / "full.mcap"
            t0 = time.perf_counter()
            record(open_source("sim", scene="table1"), path, float(seconds or 60),
                   RecorderOptions(clock=FixedLatency(), backpressure="block"))
            record_s = time.perf_counter() - t0
        one = _pipeline(path, "perception", 1, "every", workers=1)
        two = _pipeline(path, "perception", 1, "every", workers=2)
        return {"recorded_in_s": record_s, "one_worker": one, "two_workers": two,
                "same_digest": one["digest"] == two["digest"]}


def part4(path: Path, repeat: int) -> list[dict[str, Any]]:
    from replay import ReplayConfig, replay_recording
    from replay.rerun_view import rerun_log

    out = []
    with tempfile.TemporaryDirectory(prefix="kejia-bench-") as tmp:
        for kb in ("ground-truth", "perception"):
            cfg = ReplayConfig(kb_source=kb)
            wall = {"plain": float("inf"), "rerun": float("inf")}
            cpu = dict(wall)
            for _ in range(repeat):
                for mode in ("plain", "rerun"):
                    w0, c0 = time.perf_counter(), time.process_time()
                    if mode == "plain":
                        replay_recording([path], cfg)
                    else:
                        with rerun_log([path], Path(tmp) / "out.rrd", cfg) as (sink, source):
                            replay_recording([path], cfg, sinks=(sink,), source=source)
                    wall[mode] = min(wall[mode], time.perf_counter() - w0)
                    cpu[mode] = min(cpu[mode], time.process_time() - c0)
            out.append({"kb": kb, "wall_s": wall, "cpu_s": cpu,
                        "wall_ratio": wall["rerun"] / wall["plain"],
                        "cpu_ratio": cpu["rerun"] / cpu["plain"],
                        "rrd_bytes": (Path(tmp) / "out.rrd").stat().st_size})
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recording", type=Path, default=SAMPLE,
                        help="recording of parts 1 and 2 (default: the sample)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure (default 3)")
    parser.add_argument("--full-rate", type=float, default=None, metavar="S",
                        help="part 3 on S seconds recorded at full rate (default: skipped)")
    parser.add_argument("--full-rate-file", type=Path, default=None,
                        help="part 3 on this recording instead of recording one")
    parser.add_argument("--rerun", action="store_true",
                        help="part 4: the cost of logging to rerun (default: skipped)")
    parser.add_argument("--rerun-only", action="store_true",
                        help="part 4 alone (default: parts 1 and 2 first)")
    parser.add_argument("--json", type=Path, help="also write the figures as JSON")
    args = parser.parse_args()

    out: dict[str, Any] = {}
    _pipeline(args.recording, "ground-truth", 1)  # warm up imports and caches
    if args.rerun_only:
        args.rerun = True
        return _part4(args, out)
    out["read_decode_sync"] = r = part1(args.recording, args.repeat)
    print(f"1. read + decode + sync of {r['messages']} messages: {r['ours_s'] * 1e3:.0f} ms; "
          f"bare mcap reader decoding them: {r['bare_mcap_s'] * 1e3:.0f} ms; ratio "
          f"{r['ratio']:.2f} (goal >= 0.8)")
    out["pipeline"] = []
    for kb, workers in (("ground-truth", 1), ("perception", 1), ("perception", 2)):
        p = _pipeline(args.recording, kb, args.repeat, workers=workers)
        out["pipeline"].append(p)
        print(f"2. full pipeline, KB from {kb}, {workers} worker{'s' if workers > 1 else ''}: "
              f"{p['recording_s']:.1f} s in {p['wall_s']:.2f} s = {p['x_real_time']:.1f}x real "
              f"time (goal >= 5x); CPU {p['cpu_s']:.2f} s = {p['x_real_time_cpu']:.1f}x")
    if args.full_rate is not None or args.full_rate_file is not None:
        out["full_rate"] = f = part3(args.full_rate, args.full_rate_file)
        for key, label in (("one_worker", "1 worker"), ("two_workers", "2 workers")):
            p = f[key]
            print(f"3. perception on every Kinect frame, {label}: {p['recording_s']:.1f} s in "
                  f"{p['wall_s']:.1f} s = {p['x_real_time']:.2f}x real time; CPU "
                  f"{p['cpu_s']:.1f} s = {p['x_real_time_cpu']:.2f}x")
        print(f"   same digest with 1 and 2 workers: {f['same_digest']}")
    return _part4(args, out)


def _part4(args: argparse.Namespace, out: dict[str, Any]) -> int:
    if args.rerun:
        out["rerun"] = rows = part4(args.recording, args.repeat)
        for r in rows:
            print(f"4. replay --rerun, KB from {r['kb']}: wall {r['wall_s']['plain']:.2f} s -> "
                  f"{r['wall_s']['rerun']:.2f} s (x{r['wall_ratio']:.2f}), CPU "
                  f"{r['cpu_s']['plain']:.2f} s -> {r['cpu_s']['rerun']:.2f} s "
                  f"(x{r['cpu_ratio']:.2f}; goal <= x1.30), {r['rrd_bytes'] / 2**20:.1f} MiB")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
