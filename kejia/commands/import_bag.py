"""``kejia import BAG -o OUT.mcap``: a ROS 1 or ROS 2 bag in the KeJia log format."""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "import"
HELP = ("convert a ROS 1 bag or a ROS 2 bag (sqlite3 or MCAP) into a KeJia recording "
        "through a topic mapping")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, metavar="BAG",
                        help="ROS 1 .bag file or ROS 2 bag folder")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.mcap",
                        help="the KeJia recording to write")
    parser.add_argument("--topic-map", type=Path, metavar="MAP.yaml",
                        help="ROS topic -> KeJia topic mapping (default: replay/bagmap.yaml, "
                             "see docs/replay.md)")


def run(args: argparse.Namespace) -> int:
    from replay.bagimport import BagImportError, TopicMap, import_bag

    mapping = None
    if args.topic_map is not None:
        try:
            text = args.topic_map.read_text(encoding="utf-8")
        except OSError as err:
            raise BagImportError(f"cannot read topic mapping {args.topic_map}: "
                                 f"{err.strerror}") from err
        mapping = TopicMap.loads(text, str(args.topic_map))
    report = import_bag(args.bag, args.output, mapping)
    print("\n".join(report.lines()))
    return 0
