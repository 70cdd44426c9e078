"""``kejia perceive``: the knowledge base perception builds from sensor data.

Three inputs: a recording (the Kinect frames up to ``--at``, with tracking), an RGB-D pair
of image files with their intrinsics, or a point cloud (``.pcd``, ``.ply``; organised or
not). The KB is printed as the paper's Table 1 or, with ``--json``, in the ``kejia.kb/1``
form; ``--labels`` writes one object id per input point (0: no object).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

NAME = "perceive"
HELP = "perceive the table top: objects, names and the six spatial relations (Table 1)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", nargs="*", type=Path, metavar="REC.mcap",
                        help="recording file(s) to perceive (or give --rgb/--depth or --cloud)")
    parser.add_argument("--at", type=float, default=None, metavar="SECONDS",
                        help="perceive the Kinect frames up to this time after the first "
                             "one (default: all of them)")
    parser.add_argument("--rgb", type=Path, metavar="FILE", help="colour image file")
    parser.add_argument("--depth", type=Path, metavar="FILE",
                        help="depth image file registered to --rgb")
    parser.add_argument("--intrinsics", type=Path, metavar="FILE",
                        help="intrinsics of the depth image: PCL XML, JSON (fx, fy, cx, cy "
                             "or K) or ROS camera_info YAML")
    parser.add_argument("--depth-scale", type=float, default=None, metavar="S",
                        help="metres per depth unit (default: the intrinsics file's, else "
                             "0.001 for 16-bit and 1 for float depth)")
    parser.add_argument("--cloud", type=Path, metavar="FILE",
                        help="point cloud (.pcd or .ply), organised or not, camera frame")
    parser.add_argument("--library", type=Path, default=None, metavar="FILE",
                        help="object library (kejia objects learn; default: the shipped one)")
    parser.add_argument("--no-recognition", action="store_true",
                        help="geometry only: every object is 'unknown'")
    parser.add_argument("--labels", type=Path, default=None, metavar="OUT.npy|OUT.png",
                        help="write one label per input point (0 none, else the KB id), in "
                             "input order: .npy (uint16, flat), or .png (16-bit image)")
    parser.add_argument("--json", action="store_true", help="print the kejia.kb/1 JSON form")
    parser.add_argument("--verbose", "-v", action="store_true",
                        help="also print the table plane, what was rejected and timings")


def _library(args: argparse.Namespace) -> Any:
    if args.no_recognition:
        return None
    from pipeline.perception.library import LibraryError, ObjectLibrary

    if args.library is not None:
        try:
            return ObjectLibrary.loads(args.library.read_bytes())
        except LibraryError as err:
            raise LibraryError(f"{args.library}: {err}") from err
    from pipeline.perception.recognition import default_library

    try:
        return default_library()
    except LibraryError as err:
        print(f"kejia perceive: warning: {err}; objects stay 'unknown'", file=sys.stderr)
        return None


def run(args: argparse.Namespace) -> int:
    from pipeline.perception.frame import PerceptionConfig, PerceptionError
    from pipeline.perception.perceiver import perceive, perceive_points

    config = PerceptionConfig()
    modes = [bool(args.recording), args.rgb is not None or args.depth is not None,
             args.cloud is not None]
    if sum(modes) != 1:
        raise PerceptionError("give one input: a recording, --rgb/--depth/--intrinsics, or "
                              "--cloud")
    library = _library(args)
    organised: tuple[int, int] | None = None
    image_labels = False
    if args.recording:
        from replay.reader import open_recording
        from replay.sensors import perceive_recording

        with open_recording(*args.recording) as rec:
            frame = perceive_recording(rec, args.at, config, library)
        source = ", ".join(map(str, args.recording))
        image_labels = True
    elif args.cloud is None:
        from replay.sensors import bundle_from_files

        if args.rgb is None or args.depth is None or args.intrinsics is None:
            raise PerceptionError("an RGB-D input needs --rgb, --depth and --intrinsics "
                                  "(no calibration, no back-projection)")
        bundle = bundle_from_files(args.rgb, args.depth, args.intrinsics, args.depth_scale)
        frame = perceive(bundle, config, library)
        source = f"{args.rgb} + {args.depth}"
        image_labels = True
    else:
        from replay.sensors import SensorError, bundle_from_cloud, read_cloud

        cloud = read_cloud(args.cloud)
        source = str(args.cloud)
        try:
            bundle = bundle_from_cloud(cloud)
        except SensorError:
            bundle = None
        if bundle is not None:
            organised = cloud.shape
            frame = perceive(bundle, config, library)
        else:
            frame = perceive_points(cloud.points, config, colours=cloud.colours)
    if frame.plane is None:
        raise PerceptionError(f"{source}: {frame.reason}")
    if args.labels is not None:
        _write_labels(args.labels, frame.labels, image_labels or organised is not None)
    if args.json:
        data = frame.kb.to_json_dict()
        data["perception"] = {"source": source, "frame": frame.frame, "reason": frame.reason}
        print(json.dumps(data, indent=2))
        return 0
    _print_table(frame, source, args.verbose)
    return 0


def _write_labels(path: Path, labels: Any, image: bool) -> None:
    import numpy as np

    from pipeline.perception.frame import PerceptionError
    from recorder.atomic import atomic_output

    lab = np.asarray(labels, dtype=np.uint16)
    suffix = path.suffix.lower()
    if suffix == ".png":
        if not image or lab.ndim != 2 or lab.shape[0] == 1:
            raise PerceptionError(f"{path}: PNG labels need an image or organised input "
                                  "(use .npy)")
        import cv2

        ok, buf = cv2.imencode(".png", lab)
        if not ok:  # pragma: no cover - OpenCV encodes any uint16 image
            raise OSError(f"{path}: cannot encode the labels as PNG")
        data = buf.tobytes()
    elif suffix == ".npy":
        import io

        out = io.BytesIO()
        np.save(out, lab.reshape(-1), allow_pickle=False)
        data = out.getvalue()
    else:
        raise PerceptionError(f"{path}: labels are written as .npy or .png, not "
                              f"{suffix or 'no suffix'}")
    with atomic_output(path) as f:
        f.write(data)


def _print_table(frame: Any, source: str, verbose: bool) -> None:
    from pipeline.kb import Relation

    kb = frame.kb
    n = len(kb.objects)
    print(f"perceived {source}: {n} object{'s' if n != 1 else ''}")
    if frame.frame == "table":
        print("frame: derived from the table plane (no transforms): z up along its normal, "
              "x away from the sensor, origin below the sensor on the table")
    else:
        print("frame: base_link (the recorded transforms)")
    rows = [["id", "name", "categories", *(r.value for r in Relation)]]
    for o in kb.objects:
        rows.append([str(o.id), o.name, ", ".join(o.categories) or "-",
                     *(", ".join(map(str, sorted(kb.related(o.id, r)))) or "-"
                       for r in Relation)])
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    for r in rows:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())
    if not kb.objects:
        print(f"  (none: {frame.reason})")
    if verbose:
        p = frame.plane
        print(f"table: normal {tuple(round(v, 3) for v in p.normal)}, height "
              f"{p.height:.3f} m, tilt {p.tilt_deg:.1f} deg, {p.inliers} inliers, extent "
              f"x {p.extent_min[0]:.2f}..{p.extent_max[0]:.2f} m, "
              f"y {p.extent_min[1]:.2f}..{p.extent_max[1]:.2f} m")
        for o in frame.objects:
            print(f"  {o.id} {o.name}: centre {tuple(round(v, 3) for v in o.center)} m, "
                  f"size {tuple(round(v, 3) for v in o.size)} m, {o.points} points"
                  + (f", split by {o.split_by}" if o.split_by else ""))
        for r in frame.rejections:
            print(f"  rejected ({r.stage}) {r.what}: {r.reason}")
        print("  timings: " + ", ".join(f"{k} {v * 1000:.0f} ms"
                                        for k, v in frame.timings.items()))
