"""One module per sub-command of ``kejia``.

Each module defines ``NAME``, ``HELP`` and two functions:

- ``add_arguments(parser: argparse.ArgumentParser) -> None`` declares its options;
- ``run(args: argparse.Namespace) -> int`` does the work and returns the exit code.

Modules import heavy dependencies (open3d, clingo, rerun) inside ``run`` so that
``kejia --help`` stays fast. They are listed in :data:`kejia.cli.COMMANDS`.

``add_arguments`` may import the packages, for the choices and defaults that its help
states. A parser made with ``lazy=True`` (``kejia``'s own, :func:`kejia.cli.main`) calls it
only for the sub-command that the command line chooses, so that a command pays for the
imports of its own options and not for every other command's (``kejia --help`` imports
none of the packages); the eager parser (the default) declares every option at once, for
the tests and tools that read the parser.
"""

from __future__ import annotations

import argparse
import functools
import importlib
from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import Any

__all__ = ["add_subcommands", "run_group"]


def _load(module_name: str) -> ModuleType | None:
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name == module_name:  # the command is not part of this build
            return None
        raise


_LAZY = "_kejia_lazy"  # the attribute that marks a parser whose sub-commands are lazy


class _LazySubParsers(argparse._SubParsersAction):  # type: ignore[type-arg]
    """Sub-commands whose options are declared when the command line chooses one."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.pending: dict[str, Callable[[], None]] = {}  # name -> its declaration

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: str | Sequence[Any] | None, option_string: str | None = None) -> None:
        if isinstance(values, Sequence) and values:
            declare = self.pending.pop(str(values[0]), None)
            if declare is not None:
                declare()
        super().__call__(parser, namespace, values, option_string)


def add_subcommands(parser: argparse.ArgumentParser, table: Mapping[str, str], *, dest: str,
                    metavar: str, run_attr: str, lazy: bool | None = None) -> None:
    """Give ``parser`` one sub-command per ``name -> module`` of ``table`` (in order); the
    chosen module's ``run`` lands in ``args.<run_attr>``. Modules missing from this build
    are left out. With ``lazy`` (default: as the parser's own parent was made), a
    sub-command's ``add_arguments`` runs only when the command line chooses it."""
    if lazy is None:
        lazy = bool(getattr(parser, _LAZY, False))
    sub = (parser.add_subparsers(dest=dest, metavar=metavar, action=_LazySubParsers) if lazy
           else parser.add_subparsers(dest=dest, metavar=metavar))
    for name, module_name in table.items():
        module = _load(module_name)
        if module is None:
            continue
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        p.set_defaults(**{run_attr: module.run})
        if lazy:
            setattr(p, _LAZY, True)
            assert isinstance(sub, _LazySubParsers)
            sub.pending[name] = functools.partial(module.add_arguments, p)
        else:
            module.add_arguments(p)


def run_group(args: argparse.Namespace) -> int:
    """The ``run`` of a command group (``kejia annotate``, ``eval``, ``objects``): the chosen
    action (``args._action``), or the group's help and exit status 2 when none was given."""
    action = getattr(args, "_action", None)
    if action is None:
        args._group_parser.print_help()
        return 2
    return int(action(args))
