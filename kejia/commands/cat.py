"""``kejia cat``: the decoded messages of recordings, one line each (JSON Lines with --json)."""

from __future__ import annotations

import argparse

from kejia.commands._selection import add_reading_arguments, add_selection_arguments, selection_of

NAME = "cat"
HELP = "print the decoded messages of MCAP files, one a line (images summarised)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_reading_arguments(parser, several="several are merged by log time")
    add_selection_arguments(parser)
    parser.add_argument("--json", action="store_true",
                        help="one JSON object a line (JSON Lines) instead of text")


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    from functools import partial

    from kejia.commands._selection import warn
    from recorder.cat import cat_messages

    out = sys.stdout
    for message in cat_messages(args.files, selection_of(args), skip_damaged=args.skip_damaged,
                                warn=partial(warn, NAME)):
        if args.json:
            out.write(json.dumps(message.to_json_dict(), ensure_ascii=False) + "\n")
        else:
            out.write(message.line() + "\n")
    return 0
