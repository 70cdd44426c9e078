"""``kejia annotate``: the command group for datasets (generate examples, train the parser).

Each action is a module with ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int``, exactly like a top-level command, listed in :data:`ACTIONS`.
Adding an action is one module and one line here.
"""

from __future__ import annotations

import argparse
import importlib
from types import ModuleType

NAME = "annotate"
HELP = "build WEG-style datasets and train the semantic parser on them"

# Action name -> module; the order is the order of ``kejia annotate --help``.
ACTIONS: dict[str, str] = {
    "generate": "kejia.commands.annotate_generate",
    "train": "kejia.commands.annotate_train",
}


def _load(module_name: str) -> ModuleType | None:
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name == module_name:  # the action is not part of this build
            return None
        raise


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    for name, module_name in ACTIONS.items():
        module = _load(module_name)
        if module is None:
            continue
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_action=module.run)
    parser.set_defaults(_group_parser=parser)


def run(args: argparse.Namespace) -> int:
    action = getattr(args, "_action", None)
    if action is None:
        args._group_parser.print_help()
        return 2
    return int(action(args))
