"""Benchmark: perception per 640x480 Kinect frame, on one core.

    .venv/bin/python benchmarks/perception.py [--frames 10] [--repeat 3]
                                              [--library FILE] [--no-recognition]
                                              [--json]

Frames are the Kinect frames of ``recordings/table1.mcap`` (read once through the replay,
then timed in memory). The process is pinned to one thread (``OMP_NUM_THREADS``,
``OPENBLAS_NUM_THREADS`` and OpenCV's threads set to 1 before numpy, OpenCV and open3d
load), so the figures are those of one core.

- **segmentation + relations**: :func:`pipeline.perception.perceiver.perceive` without a
  library (back-projection, table plane, clustering, splits, boxes, ids, Kinect masks and
  labels, relations with their probabilities), each frame ``--repeat`` times; median and
  p95 of wall time and of process CPU time per frame, and the median and p95 of every
  stage (``PerceptionFrame.timings``, CPU seconds: ``back_projection`` of the 2x2 grid,
  ``table`` the RANSAC plane with its refinement and extent, ``points_above`` the height
  of every pixel and the back-projection of those above the table inside its outline,
  ``clustering`` the voxel grid's components, ``splitting`` the nested merge, depth-edge
  parts and height profiles, ``recognition`` the boxes, tracking and recognition of new
  objects, ``masks`` the Kinect masks with their depth holes and the label image,
  ``relations`` the relations, their probabilities and the KB); the 1394 masks (the
  z-buffered registration to the 1394 view) are painted when first read, so their cost
  (reading every object's) is given apart;
- **recognition of a new object**: for every object of the first frame, its region of
  the 1394 view recognised against the library with the view's intrinsics, as perception
  does (SIFT extraction once per region, the first pass through the library's coarse
  index, exact matching against the best candidates, verification by pose and
  homographies: what a new or changed object costs; tracked objects cost nothing), median
  and p95 per object; the coarse index is built once per library before (its CPU time is
  given apart).

The machine is shared (the development machine has two cores and runs other jobs), so
wall times vary with its load; CPU times vary much less.
"""

from __future__ import annotations

import os

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
for _var in _THREAD_VARS:
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

cv2.setNumThreads(1)


def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values) * 1000
    return {"median_ms": round(float(np.median(a)), 1),
            "p95_ms": round(float(np.percentile(a, 95)), 1), "n": len(values)}


def _bundles(n: int, path: Path = REPO / "recordings" / "table1.mcap") -> list[Any]:
    from replay.reader import open_recording
    from replay.sensors import recording_bundles

    out = []
    with open_recording(path) as rec:
        for b in recording_bundles(rec):
            out.append(b)
            if len(out) == n:
                break
    return out


def _library(path: Path | None) -> Any:
    from pipeline.perception.library import LibraryError, ObjectLibrary
    from pipeline.perception.recognition import default_library

    if path is not None:
        return ObjectLibrary.loads(path.read_bytes())
    try:
        return default_library()
    except LibraryError as err:
        print(f"no library ({err}): recognition not timed", file=sys.stderr)
        return None


def bench_segmentation(bundles: list[Any], repeat: int) -> dict[str, Any]:
    from pipeline.perception.perceiver import perceive

    perceive(bundles[0])  # warm-up: imports, caches
    wall, cpu, hires = [], [], []
    stages: dict[str, list[float]] = {}
    for b in bundles:
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            frame = perceive(b)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            for k, v in frame.timings.items():
                stages.setdefault(k, []).append(v)
            c0 = time.process_time()  # the 1394 masks, painted when first read
            for o in frame.objects:
                _ = o.hires_mask
            hires.append(time.process_time() - c0)
    return {"wall": _stats(wall), "cpu": _stats(cpu),
            "stages_median_ms": {k: round(float(np.median(v)) * 1000, 1)
                                 for k, v in stages.items()},
            "stages_p95_ms": {k: round(float(np.percentile(v, 95)) * 1000, 1)
                              for k, v in stages.items()},
            "hires_masks_cpu": _stats(hires), "objects": len(frame.objects)}


def bench_recognition(bundle: Any, library: Any, repeat: int) -> dict[str, Any]:
    from pipeline.perception import stages
    from pipeline.perception.frame import PerceptionConfig
    from pipeline.perception.naming import RegionRecognizer, recognition_view, view_intrinsics
    from pipeline.perception.recognition import RecognitionConfig

    rcfg = RecognitionConfig()
    c0 = time.process_time()
    if hasattr(library, "coarse_index"):  # built once per library, on first use
        library.coarse_index(rcfg.index_cells, rcfg.index_iterations)
    index_s = time.process_time() - c0
    cfg = PerceptionConfig()
    ctx = stages.prepare(bundle, cfg, [], {})
    assert not isinstance(ctx, str), ctx
    ctx.library = library
    segs = stages.segments(ctx)
    lab, _, image = recognition_view(ctx, segs)
    wall, cpu, extract = [], [], []
    names = []
    for _ in range(repeat):
        for k in range(len(segs)):
            t0, c0 = time.perf_counter(), time.process_time()
            run = RegionRecognizer(library, image, lab == k + 1, cfg.crop_margin_px,
                                   view_intrinsics(ctx))
            t1 = time.perf_counter()
            rec = run()
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            extract.append(t1 - t0)
            names.append(rec.name if rec is not None else None)
    return {"wall": _stats(wall), "cpu": _stats(cpu), "features_median_ms":
            round(float(np.median(extract)) * 1000, 1), "regions": len(segs),
            "names": names[:len(segs)], "index_build_cpu_ms": round(index_s * 1000, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=10, help="Kinect frames (default 10)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per frame (default 3)")
    ap.add_argument("--library", type=Path, default=None,
                    help="object library (default: the shipped one)")
    ap.add_argument("--no-recognition", action="store_true",
                    help="time segmentation + relations only (default: both)")
    ap.add_argument("--recognition-only", action="store_true",
                    help="time recognition only, on the first frame (default: both)")
    ap.add_argument("--json", action="store_true", help="print JSON")
    ap.add_argument("--recording", type=Path, default=REPO / "recordings" / "table1.mcap",
                    help="the recording whose Kinect frames are timed (default: the "
                         "sample, recordings/table1.mcap)")
    args = ap.parse_args(argv)
    bundles = _bundles(1 if args.recognition_only else args.frames, args.recording)
    out: dict[str, Any] = {"frames": len(bundles),
                           "size": f"{bundles[0].camera.width}x{bundles[0].camera.height}",
                           "threads": {"cv2": cv2.getNumThreads(),
                                       **{v: os.environ[v] for v in _THREAD_VARS}},
                           "load_average": [round(x, 2) for x in os.getloadavg()]}
    if not args.recognition_only:
        out["segmentation_relations"] = bench_segmentation(bundles, args.repeat)
    lib = None if args.no_recognition else _library(args.library)
    if lib is not None:
        out["recognition_per_new_object"] = bench_recognition(bundles[0], lib, args.repeat)
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{out['frames']} frame{'s' if out['frames'] != 1 else ''} of {out['size']}, "
          "one thread (OMP/OPENBLAS/MKL_NUM_THREADS=1, cv2.setNumThreads(1)); CPU time is "
          "time.process_time(); load average "
          + " ".join(f"{x:g}" for x in out["load_average"]))
    s = out.get("segmentation_relations")
    if s is not None:
        _print_segmentation(s)
    if "recognition_per_new_object" in out:
        r = out["recognition_per_new_object"]
        print(f"recognition of a new object: wall median {r['wall']['median_ms']} ms, p95 "
              f"{r['wall']['p95_ms']} ms; CPU median {r['cpu']['median_ms']} ms, p95 "
              f"{r['cpu']['p95_ms']} ms (SIFT extraction {r['features_median_ms']} ms; "
              f"{r['regions']} regions; the library's coarse index built once in "
              f"{r['index_build_cpu_ms']} ms CPU)")
    return 0


def _print_segmentation(s: dict[str, Any]) -> None:
    print(f"segmentation + relations per frame: wall median {s['wall']['median_ms']} ms, "
          f"p95 {s['wall']['p95_ms']} ms; CPU median {s['cpu']['median_ms']} ms, "
          f"p95 {s['cpu']['p95_ms']} ms ({s['objects']} objects)")
    print("  stages (CPU ms, median / p95): " + ", ".join(
        f"{k} {v} / {s['stages_p95_ms'][k]}" for k, v in s["stages_median_ms"].items()))
    print(f"  the 1394 masks of all objects when read (not in the frame's time): CPU median "
          f"{s['hires_masks_cpu']['median_ms']} ms, p95 {s['hires_masks_cpu']['p95_ms']} ms")


if __name__ == "__main__":
    raise SystemExit(main())
