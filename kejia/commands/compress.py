"""``kejia compress``: re-encode the images and the chunks of a recording."""

from __future__ import annotations

import argparse

from kejia.commands._selection import add_compression_argument, add_reading_arguments

NAME = "compress"
HELP = "re-encode an MCAP file: image codecs (raw, jpeg, png) and chunk compression"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_reading_arguments(parser, several="several are read as one recording (not modified)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="the file to write (replaced only when it succeeds)")
    parser.add_argument("--rgb", choices=("raw", "jpeg"), default=None,
                        help="colour image codec; jpeg is lossy (default: as in IN)")
    parser.add_argument("--depth", choices=("raw", "png"), default=None,
                        help="depth image codec; both are lossless (default: as in IN)")
    parser.add_argument("--jpeg-quality", type=int, default=90, metavar="1-100",
                        help="quality of the images converted to jpeg (default 90)")
    parser.add_argument("--png-level", type=int, default=1, metavar="0-9",
                        help="zlib level of the images converted to png (default 1: fast)")
    add_compression_argument(parser)


def run(args: argparse.Namespace) -> int:
    from functools import partial

    from kejia.commands._selection import warn
    from kejia.progress import progress
    from recorder.edit import compress_recording
    from recorder.mcapfile import Compression
    from recorder.reencode import ReencodeOptions
    from recorder.topics import ImageCodec

    options = ReencodeOptions(
        rgb=ImageCodec(args.rgb) if args.rgb else None,
        depth=ImageCodec(args.depth) if args.depth else None,
        jpeg_quality=args.jpeg_quality, png_level=args.png_level)
    report = compress_recording(args.files, args.output, options,
                                compression=Compression(args.compression),
                                skip_damaged=args.skip_damaged,
                                progress=partial(progress, label="compress"))
    for warning in report.warnings:
        warn(NAME, warning)
    print(report.summary())
    return 0
