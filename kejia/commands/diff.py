"""``kejia diff A B``: two derived outputs compared topic by topic, message by message."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

NAME = "diff"
HELP = ("compare two derived MCAP files (topic by topic, message by message) or two JSON "
        "summaries of kejia replay; exit 1 when they differ")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("a", type=Path, metavar="A", help="derived MCAP or JSON summary")
    parser.add_argument("b", type=Path, metavar="B", help="the same kind of file to compare with")
    parser.add_argument("--max", type=int, default=100, metavar="N",
                        help="print at most N differences (default 100)")


def run(args: argparse.Namespace) -> int:
    from replay.diff import diff_files

    differences = diff_files(args.a, args.b)
    if not differences:
        print(f"{args.a} and {args.b} hold the same messages")
        return 0
    n = len(differences)
    print(f"{n} difference{'s' if n != 1 else ''} ({args.a} -> {args.b}):")
    for line in differences[: max(args.max, 0)]:
        print(f"  {line}")
    if n > args.max:
        print(f"  ... and {n - args.max} more", file=sys.stderr)
    return 1
