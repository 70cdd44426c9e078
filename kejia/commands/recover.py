"""``kejia recover``: restore the intact messages of a crashed or damaged recording."""

from __future__ import annotations

import argparse

NAME = "recover"
HELP = ("rebuild a valid MCAP file from a crashed or damaged recording: every intact "
        "message is kept, every loss is reported")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="the damaged MCAP file (not modified)")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="output file (default: NAME.recovered.mcap beside FILE, whatever "
                             "FILE's extension); written to a temporary file and renamed, so "
                             "a failure leaves an existing OUT as it was")
    parser.add_argument("--no-salvage", action="store_true",
                        help="keep only intact chunks, not the complete messages at the start "
                             "of the chunk the crash cut off (they have no CRC to check; "
                             "default: salvage them)")
    from recorder.mcapfile import Compression

    parser.add_argument("--compression", choices=[c.value for c in Compression],
                        default=Compression.ZSTD.value,
                        help="chunk compression of the output (default zstd)")


def run(args: argparse.Namespace) -> int:
    from recorder.recovery import recover

    report = recover(args.file, args.output, salvage=not args.no_salvage,
                     compression=args.compression)
    print(report.summary())
    return 0
