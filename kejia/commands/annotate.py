"""``kejia annotate``: the command group for datasets (generate examples, extract scenes
from recordings, the annotation tool, merge and agreement, train the parser).

Each action is a module with ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``, exactly like a top-level command, listed in :data:`ACTIONS`.
Adding an action is one module and one line here.
"""

from __future__ import annotations

import argparse

from kejia.commands import add_subcommands, run_group

NAME = "annotate"
HELP = ("build WEG-style datasets (generated, or annotated from recordings in a web tool) "
        "and train the semantic parser on them")

# Action name -> module; the order is the order of ``kejia annotate --help``.
ACTIONS: dict[str, str] = {
    "generate": "kejia.commands.annotate_generate",
    "extract": "kejia.commands.annotate_extract",
    "serve": "kejia.commands.annotate_serve",
    "merge": "kejia.commands.annotate_merge",
    "agreement": "kejia.commands.annotate_agreement",
    "train": "kejia.commands.annotate_train",
    "curves": "kejia.commands.annotate_curves",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_subcommands(parser, ACTIONS, dest="action", metavar="ACTION", run_attr="_action")
    parser.set_defaults(_group_parser=parser)


run = run_group
