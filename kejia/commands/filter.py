"""``kejia filter``: the messages of some topics and a time window into a new file."""

from __future__ import annotations

import argparse

from kejia.commands._selection import (
    add_compression_argument,
    add_reading_arguments,
    add_selection_arguments,
    selection_of,
)

NAME = "filter"
HELP = "copy the messages of some topics and a time window of an MCAP file to a new file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_reading_arguments(parser, several="several are read as one recording (not modified)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="the file to write (replaced only when the filter succeeds)")
    add_selection_arguments(parser)
    add_compression_argument(parser)


def run(args: argparse.Namespace) -> int:
    from functools import partial

    from kejia.commands._selection import warn
    from kejia.progress import progress
    from recorder.edit import filter_recording
    from recorder.mcapfile import Compression

    report = filter_recording(args.files, args.output, selection_of(args),
                              compression=Compression(args.compression),
                              skip_damaged=args.skip_damaged,
                              progress=partial(progress, label="filter"))
    for warning in report.warnings:
        warn(NAME, warning)
    print(report.summary())
    return 0
