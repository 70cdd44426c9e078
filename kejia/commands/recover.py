"""``kejia recover``: restore the messages of a recording whose process was killed."""

from __future__ import annotations

import argparse

NAME = "recover"
HELP = "rebuild a valid MCAP file from a crashed recording (no summary or footer)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="the damaged MCAP file (not modified)")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="output file (default FILE.recovered.mcap)")
    parser.add_argument("--no-salvage", action="store_true",
                        help="keep only complete chunks, not the complete messages of the "
                             "chunk the crash cut off")
    parser.add_argument("--compression", choices=("none", "lz4", "zstd"), default="zstd")


def run(args: argparse.Namespace) -> int:
    from recorder.recover import recover

    report = recover(args.file, args.output, salvage=not args.no_salvage,
                     compression=args.compression)
    print(report.summary())
    return 0
