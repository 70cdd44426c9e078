"""Options shared by the commands that read part of a recording: topics and a time window."""

from __future__ import annotations

import argparse

from recorder.selection import Selection, SelectionError, TimeBound, parse_topics

__all__ = [
    "add_compression_argument",
    "add_reading_arguments",
    "add_selection_arguments",
    "selection_of",
    "warn",
]

_TIME_HELP = ("seconds from the recording's start (its first message), e.g. 2.5, or an "
              "absolute log time in ns, e.g. 1767225600001000000ns")


def _time_bound(text: str) -> TimeBound:
    try:
        return TimeBound.parse(text)
    except SelectionError as err:
        raise argparse.ArgumentTypeError(str(err)) from err


def add_selection_arguments(parser: argparse.ArgumentParser) -> None:
    """``--topics``, ``--exclude``, ``--start`` and ``--end``."""
    parser.add_argument("--topics", metavar="T1,T2,...",
                        help="only these topics (default: all)")
    parser.add_argument("--exclude", metavar="T1,T2,...",
                        help="leave these topics out (default: none)")
    parser.add_argument("--start", type=_time_bound, metavar="TIME",
                        help=f"first log time taken, inclusive (default: the start); {_TIME_HELP}")
    parser.add_argument("--end", type=_time_bound, metavar="TIME",
                        help="log time where the selection ends, exclusive (default: the end); "
                             "same forms as --start")


def add_compression_argument(parser: argparse.ArgumentParser) -> None:
    from recorder.mcapfile import Compression

    parser.add_argument("--compression", choices=[c.value for c in Compression],
                        default=Compression.ZSTD.value,
                        help="chunk compression of the output (default zstd)")


def selection_of(args: argparse.Namespace) -> Selection:
    """The :class:`Selection` of the parsed options."""
    return Selection(topics=parse_topics(args.topics),
                     exclude=parse_topics(args.exclude) or frozenset(),
                     start=args.start, end=args.end)


def add_reading_arguments(parser: argparse.ArgumentParser, *, several: str) -> None:
    """The inputs (files or folders) and ``--skip-damaged``; ``several`` says what
    several inputs mean."""
    parser.add_argument("files", nargs="+", metavar="IN",
                        help="MCAP files, or folders of them (the parts of a split "
                             f"recording; a missing part is named in a warning); {several}")
    parser.add_argument("--skip-damaged", action="store_true",
                        help="read around damaged chunks and records, listing them in "
                             "warnings (default: stop at the first, naming the file and byte)")


def warn(command: str, message: str) -> None:
    """``kejia COMMAND: warning: MESSAGE`` on stderr."""
    import sys

    print(f"kejia {command}: warning: {message}", file=sys.stderr)
