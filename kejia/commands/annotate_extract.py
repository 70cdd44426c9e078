"""``kejia annotate extract REC... -o DS/``: scene snapshots from recordings to annotate.

Not a top-level command: the ``annotate`` group mounts it. The work is
:func:`annotate.extract.extract_scenes`'s; a progress bar (one step per scene) shows on a
terminal.
"""

from __future__ import annotations

import argparse

NAME = "extract"
HELP = ("snapshot scenes of recordings (1394 image, Kinect colour, KB, ground truth) into "
        "an annotation dataset folder")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from annotate.extract import DEFAULT_JPEG_QUALITY, KB_SOURCE_CHOICES

    parser.add_argument("recordings", nargs="+", metavar="REC",
                        help="recordings (.mcap) to take snapshots of")
    parser.add_argument("-o", "--output", required=True, metavar="DS",
                        help="the dataset folder (created; must be empty unless --overwrite)")
    parser.add_argument("--every", default="5s", metavar="DURATION",
                        help="capture time between snapshots, e.g. 5s, 500ms, 1m "
                             "(default 5s; the first frame is always taken)")
    parser.add_argument("--kb-source", choices=KB_SOURCE_CHOICES, default="auto",
                        help="where each scene's KB comes from: the replay's perception or "
                             "ground-truth source; auto: ground truth on simulated recordings, "
                             "perception otherwise (default auto)")
    parser.add_argument("--max-scenes", type=int, metavar="N",
                        help="stop after N scenes (default: no limit)")
    parser.add_argument("--jpeg-quality", type=int, default=DEFAULT_JPEG_QUALITY, metavar="Q",
                        help=f"JPEG quality of the images, 1-100 (default {DEFAULT_JPEG_QUALITY})")
    parser.add_argument("--overwrite", action="store_true",
                        help="extract into a non-empty folder (its scene table and images are "
                             "replaced, its descriptions kept; default: refuse)")


def run(args: argparse.Namespace) -> int:
    import sys

    from annotate.extract import ExtractConfig, extract_scenes, parse_duration
    from kejia.progress import progress

    config = ExtractConfig(every_s=parse_duration(args.every), kb_source=args.kb_source,
                           jpeg_quality=args.jpeg_quality, max_scenes=args.max_scenes)
    with progress(args.max_scenes, "extracting") as tick:
        summary = extract_scenes(args.recordings, args.output, config,
                                 overwrite=args.overwrite, progress=tick)
    n = len(summary.scenes)
    used = ", ".join(f"{rec}: {src}" for rec, src in summary.sources)
    print(f"wrote {n} scene{'s' if n != 1 else ''} to {summary.table} (KB source {used})",
          file=sys.stderr)
    return 0
