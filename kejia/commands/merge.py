"""``kejia merge``: several recordings into one file, in log-time order."""

from __future__ import annotations

import argparse

from kejia.commands._selection import add_compression_argument, add_reading_arguments

NAME = "merge"
HELP = "merge MCAP files (e.g. the parts of a split recording) into one, by log time"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_reading_arguments(parser, several="two or more files (not modified); equal log "
                                          "times keep the order given")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="the file to write (replaced only when the merge succeeds)")
    add_compression_argument(parser)


def run(args: argparse.Namespace) -> int:
    from functools import partial

    from kejia.commands._selection import warn
    from kejia.progress import progress
    from recorder.edit import merge_recordings
    from recorder.mcapfile import Compression

    report = merge_recordings(args.files, args.output,
                              compression=Compression(args.compression),
                              skip_damaged=args.skip_damaged,
                              progress=partial(progress, label="merge"))
    for warning in report.warnings:
        warn(NAME, warning)
    print(report.summary())
    return 0
