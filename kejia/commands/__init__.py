"""One module per sub-command of ``kejia``.

Each module defines ``NAME``, ``HELP`` and two functions:

- ``add_arguments(parser: argparse.ArgumentParser) -> None`` declares its options;
- ``run(args: argparse.Namespace) -> int`` does the work and returns the exit code.

Modules import heavy dependencies (open3d, clingo, rerun) inside ``run`` so that
``kejia --help`` stays fast. They are listed in :data:`kejia.cli.COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Mapping
from types import ModuleType

__all__ = ["add_subcommands", "run_group"]


def _load(module_name: str) -> ModuleType | None:
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name == module_name:  # the command is not part of this build
            return None
        raise


def add_subcommands(parser: argparse.ArgumentParser, table: Mapping[str, str], *, dest: str,
                    metavar: str, run_attr: str) -> None:
    """Give ``parser`` one sub-command per ``name -> module`` of ``table`` (in order); the
    chosen module's ``run`` lands in ``args.<run_attr>``. Modules missing from this build
    are left out."""
    sub = parser.add_subparsers(dest=dest, metavar=metavar)
    for name, module_name in table.items():
        module = _load(module_name)
        if module is None:
            continue
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(**{run_attr: module.run})


def run_group(args: argparse.Namespace) -> int:
    """The ``run`` of a command group (``kejia annotate``, ``eval``, ``objects``): the chosen
    action (``args._action``), or the group's help and exit status 2 when none was given."""
    action = getattr(args, "_action", None)
    if action is None:
        args._group_parser.print_help()
        return 2
    return int(action(args))
