"""Recorder benchmark: the full KeJia sensor set at real-time pace, and raw throughput.

    .venv/bin/python benchmarks/record.py                 # 60 s, simulated KeJia (table1)
    .venv/bin/python benchmarks/record.py --duration 20 --json out.json

1. Pre-render ``--frames`` distinct frames per sensor of the simulated KeJia (Kinect RGB
   + registered depth + ground truth at 30 Hz, the 1394 camera at 15 Hz, the laser at
   40 Hz; calibrations, tf and the scripted dialogue as they come) with
   ``SimSource.prerender`` and cycle them, re-stamped, over ``--duration`` seconds
   (memory stays bounded; the encoder sees real frames).
2. Record them at real-time pace with zstd through :func:`recorder.record` (the
   same path as ``kejia record``): report drops (goal: zero) and how far the writer lags.
3. Throughput: the bare ``mcap`` Writer (``mcap.writer.Writer``, zstd) encoding and
   writing the same messages in this process, against the :class:`Recorder` writing them
   as fast as it can (``backpressure="block"``, so nothing is dropped): the ratio of the
   two throughputs (goal: at least 0.9), best of ``--repeat`` interleaved runs each, at
   the recorder's default zstd level (1) and at the bare Writer's (3).

``--sizes`` prints instead the table of docs/log-format.md: the bytes per message and
per second of each image topic, for every codec and chunk compression, on the
simulated frames and on the real Kinect frames of ``../shared/data`` (when present).

Falls back to the synthetic test source (``--source synthetic``) when the simulator is
not available. Output files go to a temporary directory and are deleted.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from recorder import logformat  # noqa: E402
from recorder.recording import record  # noqa: E402
from recorder.samples import Sample  # noqa: E402
from recorder.writer import FixedLatency, Recorder, RecorderOptions  # noqa: E402


class CycledSource:
    """``block`` (pre-rendered samples over ``period_ns``) repeated, re-stamped."""

    def __init__(self, block: list[tuple[str, Sample]], period_ns: int,
                 metadata: Mapping[str, str]) -> None:
        self.block = block
        self.period_ns = period_ns
        self.metadata = dict(metadata)
        self.start = min(s.capture_ns for _t, s in block)

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]:
        end = self.start + int(duration_s * 1e9)
        k = 0
        while True:
            shift = k * self.period_ns
            for topic, sample in self.block:
                ns = sample.capture_ns + shift
                if ns >= end:
                    return
                yield topic, replace(sample, capture_ns=ns)  # type: ignore[type-var]
            k += 1


def prepare(source_name: str, scene: str, seed: int, frames: int) -> tuple[Any, float]:
    """A source replaying ``frames`` pre-rendered frames per sensor, and the render time."""
    t0 = time.perf_counter()
    if source_name == "sim":
        from recorder.sources import open_source

        sim: Any = open_source("sim", scene=scene, seed=seed)
        source = sim.prerender(frames)
    else:
        from tests.recorder.synthetic import SyntheticSource

        synthetic = SyntheticSource(seed=seed)
        period_s = frames / synthetic.kinect_hz
        block = list(synthetic.samples(period_s))
        source = CycledSource(block, round(period_s * 1e9), synthetic.metadata)
    return source, time.perf_counter() - t0


def bare_mcap(samples: list[tuple[str, Sample]], path: Path, options: RecorderOptions
              ) -> float:
    """Seconds the bare mcap Writer takes to encode and write ``samples`` (zstd)."""
    from mcap.well_known import MessageEncoding
    from mcap.writer import CompressionType, Writer
    from mcap_protobuf.schema import build_file_descriptor_set

    start = time.perf_counter()
    with open(path, "wb") as f:
        writer = Writer(f, chunk_size=options.chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="", library="bare")
        channels: dict[str, int] = {}
        schemas: dict[str, int] = {}
        seq: dict[str, int] = {}
        for topic, sample in samples:
            msgs = [(topic, logformat.encode(sample, options.codecs))]
            msgs += logformat.mirrors(sample, options.mirrors, options.codecs)
            for t, msg in msgs:
                cid = channels.get(t)
                if cid is None:
                    name = msg.DESCRIPTOR.full_name
                    if name not in schemas:
                        schemas[name] = writer.register_schema(
                            name, "protobuf",
                            build_file_descriptor_set(type(msg)).SerializeToString())
                    cid = channels[t] = writer.register_channel(t, MessageEncoding.Protobuf,
                                                                schemas[name])
                n = seq.get(t, 0)
                seq[t] = n + 1
                ns = sample.capture_ns
                writer.add_message(cid, ns + 1_000_000, msg.SerializeToString(), ns, n)
        writer.finish()
    return time.perf_counter() - start


def kejia_recorder(samples: list[tuple[str, Sample]], path: Path, options: RecorderOptions
                   ) -> tuple[float, Any]:
    start = time.perf_counter()
    with Recorder(path, options=replace(options, backpressure="block")) as rec:
        for topic, sample in samples:
            rec.write(topic, sample)
    return time.perf_counter() - start, rec.stats


def _message_bytes(sample: Sample, options: RecorderOptions) -> int:
    from recorder.sizes import SizeProbe

    return SizeProbe(options).message_bytes(sample)


def sizes(scene: str, seed: int, frames: int) -> dict[str, Any]:
    """Mean bytes per message per image topic for every codec and compression."""
    from recorder.logformat import CodecOptions
    from recorder.sources import open_source

    sim: Any = open_source("sim", scene=scene, seed=seed)
    block = sim.prerender(frames)
    rates = {"/kinect/rgb": 30.0, "/kinect/depth": 30.0, "/camera1394/image": 15.0,
             "/sim/ground_truth": 30.0, "/laser/scan": 40.0}
    samples: dict[str, list[Sample]] = {
        "/kinect/rgb": [k[0] for k in block.kinect], "/kinect/depth": [k[1] for k in block.kinect],
        "/sim/ground_truth": [k[2] for k in block.kinect],
        "/camera1394/image": list(block.camera1394), "/laser/scan": list(block.laser)}
    real = _real_kinect()
    if real:
        samples["real /kinect/rgb"] = [r[0] for r in real]
        samples["real /kinect/depth"] = [r[1] for r in real]
        rates["real /kinect/rgb"] = rates["real /kinect/depth"] = 30.0
    table: dict[str, Any] = {}
    for compression in ("none", "zstd"):
        for rgb, depth in (("raw", "raw"), ("jpeg", "png")):
            opts = RecorderOptions(compression=compression,  # type: ignore[arg-type]
                                   codecs=CodecOptions(rgb=rgb, depth=depth), mirrors=frozenset())
            key = f"rgb {rgb}, depth {depth}, {compression}"
            table[key] = {}
            for topic, items in samples.items():
                mean = sum(_message_bytes(x, opts) for x in items) / len(items)
                table[key][topic] = {"bytes_per_message": round(mean),
                                     "MB_per_s": round(mean * rates[topic] / 1e6, 2)}
            total = sum(v["MB_per_s"] for t, v in table[key].items() if not t.startswith("real"))
            table[key]["sim total"] = {"MB_per_s": round(total, 1),
                                       "GB_per_minute": round(total * 60 / 1e3, 2)}
    return table


def _real_kinect() -> list[tuple[Sample, Sample]]:
    import cv2

    from recorder.samples import ColorImage, DepthImage

    folder = REPO.parent / "shared" / "data" / "pcl" / "kinect_frames"
    out: list[tuple[Sample, Sample]] = []
    for depth_path in sorted(folder.glob("*_depth.tiff")):
        rgb_path = Path(str(depth_path).replace("_depth.tiff", "_rgb.tiff"))
        depth = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        rgb = cv2.cvtColor(cv2.imread(str(rgb_path), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGR2RGB)
        out.append((ColorImage(1, "kinect_rgb", rgb), DepthImage(1, "kinect_rgb", depth)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--frames", type=int, default=8,
                        help="distinct pre-rendered frames per sensor, cycled")
    parser.add_argument("--source", choices=("sim", "synthetic"), default="sim")
    parser.add_argument("--scene", default="table1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--zstd-level", type=int, default=1)
    parser.add_argument("--rgb", choices=("raw", "jpeg"), default="raw",
                        help="colour codec (default raw; `kejia record` defaults to jpeg)")
    parser.add_argument("--depth", choices=("raw", "png"), default="raw",
                        help="depth codec (default raw)")
    parser.add_argument("--throughput-s", type=float, default=10.0,
                        help="seconds of data for the throughput comparison")
    parser.add_argument("--repeat", type=int, default=3,
                        help="repetitions of the throughput comparison (best of each)")
    parser.add_argument("--skip-realtime", action="store_true")
    parser.add_argument("--json", type=Path, help="also write the figures as JSON")
    parser.add_argument("--sizes", action="store_true",
                        help="print the size table per codec and compression, then stop")
    args = parser.parse_args(argv)
    if args.sizes:
        table = sizes(args.scene, args.seed, min(args.frames, 4))
        for key, rows in table.items():
            print(key)
            for topic, row in rows.items():
                print(f"  {topic:<22} " + ", ".join(f"{k} {v}" for k, v in row.items()))
        if args.json:
            args.json.write_text(json.dumps(table, indent=2) + "\n")
        return 0

    source = args.source
    if source == "sim":
        try:
            from recorder.sources import open_source

            open_source("sim", scene=args.scene, seed=args.seed)
        except Exception as err:  # not there yet: say so, use the synthetic frames
            print(f"simulator unavailable ({err}); using the synthetic source", file=sys.stderr)
            source = "synthetic"
    cycled, render_s = prepare(source, args.scene, args.seed, args.frames)
    one_second = list(cycled.samples(1.0))
    counts: dict[str, int] = {}
    for topic, _s in one_second:
        counts[topic] = counts.get(topic, 0) + 1
    print(f"source {source}: pre-rendered {args.frames} frames per sensor in {render_s:.1f} s;"
          " per second: " + ", ".join(f"{t} {n}" for t, n in sorted(counts.items())))
    from recorder.logformat import CodecOptions

    options = RecorderOptions(zstd_level=args.zstd_level, clock=FixedLatency(),
                              codecs=CodecOptions(rgb=args.rgb, depth=args.depth))
    figures: dict[str, Any] = {"source": source, "scene": args.scene,
                               "duration_s": args.duration, "frames": args.frames,
                               "zstd_level": args.zstd_level, "rgb": args.rgb,
                               "depth": args.depth,
                               "samples_per_second": len(one_second)}
    with tempfile.TemporaryDirectory(prefix="kejia-bench-") as tmp:
        tmpdir = Path(tmp)
        if not args.skip_realtime:
            t0 = time.perf_counter()
            last_progress: list[Any] = []
            stats = record(cycled, tmpdir / "realtime.mcap", args.duration, options,
                           realtime=True, progress=last_progress.append)
            wall = time.perf_counter() - t0
            raw = sum(logformat.encode(s, options.codecs).ByteSize() for _t, s in one_second)
            figures.update({
                "realtime_wall_s": wall, "realtime_overrun_s": wall - args.duration,
                "dropped": stats.total_dropped, "dropped_per_topic": dict(stats.dropped),
                "messages": stats.total_written, "file_bytes": stats.bytes_written,
                "raw_MB_per_s": raw / 1e6,
                "compression_ratio": raw * args.duration / stats.bytes_written,
            })
            print(f"real time: {args.duration:g} s recorded in {wall:.2f} s wall, "
                  f"{stats.total_written} messages, {stats.total_dropped} dropped, "
                  f"{stats.bytes_written / 1e6:.0f} MB (raw {figures['raw_MB_per_s']:.1f} MB/s,"
                  f" x{figures['compression_ratio']:.2f} compression)")
        samples = list(cycled.samples(args.throughput_s))
        payload_total = sum(logformat.encode(s, options.codecs).ByteSize() for _t, s in samples)
        # interleaved repetitions, best of each: the machine is shared, timings are noisy
        bare_runs, ours_runs, ours3_runs = [], [], []
        ours_stats: Any = None
        for _rep in range(args.repeat):
            bare_runs.append(bare_mcap(samples, tmpdir / "bare.mcap", options))
            seconds, ours_stats = kejia_recorder(samples, tmpdir / "ours.mcap", options)
            ours_runs.append(seconds)
            ours3_runs.append(kejia_recorder(samples, tmpdir / "ours3.mcap",
                                             replace(options, zstd_level=3))[0])
        bare_s, ours_s, ours3_s = min(bare_runs), min(ours_runs), min(ours3_runs)
        bare3_s = bare_s  # the bare Writer compresses at zstd's default level, 3
        figures.update({
            "repeat": args.repeat, "bare_runs_s": bare_runs, "recorder_runs_s": ours_runs,
            "recorder_level3_runs_s": ours3_runs,
            "throughput_data_s": args.throughput_s,
            "bare_mcap_s": bare_s, "recorder_s": ours_s, "recorder_level3_s": ours3_s,
            "bare_MB_per_s": payload_total / bare_s / 1e6,
            "recorder_MB_per_s": payload_total / ours_s / 1e6,
            "throughput_ratio": bare_s / ours_s,
            "throughput_ratio_same_level": bare3_s / ours3_s,
            "bare_file_bytes": (tmpdir / "bare.mcap").stat().st_size,
            "recorder_file_bytes": ours_stats.bytes_written,
        })
        print(f"throughput ({args.throughput_s:g} s of data, {payload_total / 1e6:.0f} MB): "
              f"bare mcap Writer (zstd 3) {figures['bare_MB_per_s']:.0f} MB/s, "
              f"Recorder (zstd {args.zstd_level}) {figures['recorder_MB_per_s']:.0f} MB/s: "
              f"ratio {figures['throughput_ratio']:.2f}; at the same zstd level 3: "
              f"{figures['throughput_ratio_same_level']:.2f}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
