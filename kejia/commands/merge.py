"""``kejia merge``: several recordings into one file, in log-time order."""

from __future__ import annotations

import argparse

from kejia.commands._selection import add_compression_argument

NAME = "merge"
HELP = "merge MCAP files (e.g. the parts of a split recording) into one, by log time"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help="two or more MCAP files (not modified); equal log times keep "
                             "the order given")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="the file to write (replaced only when the merge succeeds)")
    add_compression_argument(parser)


def run(args: argparse.Namespace) -> int:
    from functools import partial

    from kejia.progress import progress
    from recorder.edit import merge_recordings
    from recorder.mcapfile import Compression

    report = merge_recordings(args.files, args.output,
                              compression=Compression(args.compression),
                              progress=partial(progress, label="merge"))
    print(report.summary())
    return 0
