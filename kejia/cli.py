"""Entry point of the ``kejia`` command: a thin dispatcher over :mod:`kejia.commands`.

Errors of the packages (their root exceptions) are printed as one line, without a
traceback, and give exit status 1; bad usage gives 2 (argparse's convention).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Sequence

from kejia import __version__
from kejia.commands import add_subcommands

__all__ = ["COMMANDS", "build_parser", "main"]

# Sub-command name -> module. The order is the order of ``kejia --help``.
COMMANDS: dict[str, str] = {
    "record": "kejia.commands.record",
    "info": "kejia.commands.info",
    "recover": "kejia.commands.recover",
    "cat": "kejia.commands.cat",
    "filter": "kejia.commands.filter",
    "merge": "kejia.commands.merge",
    "compress": "kejia.commands.compress",
    "sources": "kejia.commands.sources",
    "parse": "kejia.commands.parse",
    "ground": "kejia.commands.ground",
    "chat": "kejia.commands.chat",
    "plan": "kejia.commands.plan",
    "annotate": "kejia.commands.annotate",
    "perceive": "kejia.commands.perceive",
    "replay": "kejia.commands.replay",
    "diff": "kejia.commands.diff",
    "import": "kejia.commands.import_bag",
    "demo": "kejia.commands.demo",
    "objects": "kejia.commands.objects",
    "eval": "kejia.commands.eval",
    "view": "kejia.commands.view",
}

# The root exception of each package (module -> class). A root is looked up only once its
# module is loaded: an error of a package that was never imported cannot occur, and
# ``kejia --help`` does not import the packages.
_ROOTS: dict[str, str] = {
    "recorder.errors": "RecorderError",
    "sim.errors": "SimError",
    "pipeline.errors": "PipelineError",
    "replay.errors": "ReplayError",
    "annotate.errors": "AnnotateError",
}


def _handled() -> tuple[type[BaseException], ...]:
    roots = [getattr(sys.modules[m], name) for m, name in _ROOTS.items() if m in sys.modules]
    return (OSError, *roots)


def build_parser(*, lazy: bool = False) -> argparse.ArgumentParser:
    """``kejia``'s parser; ``lazy``: each sub-command's options are declared only when the
    command line chooses it (what :func:`main` does, so that a command imports only what its
    own options need), else all at once (for reading the parser)."""
    parser = argparse.ArgumentParser(
        prog="kejia", description="Record, replay, annotate and debug KeJia sessions.")
    parser.add_argument("--version", action="version", version=f"kejia {__version__}")
    add_subcommands(parser, COMMANDS, dest="command", metavar="COMMAND", run_attr="_run",
                    lazy=lazy)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser(lazy=True)
    args = parser.parse_args(argv)
    run = getattr(args, "_run", None)
    if run is None:
        parser.print_help()
        return 2
    try:
        return int(run(args))
    except BrokenPipeError:
        # The reader went away (``kejia info x.mcap | head``): not an error of ours.
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as err:
        if not isinstance(err, _handled()):
            raise  # a bug: the traceback is what a report needs
        print(f"{_prog(args)}: error: {_message(err)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{_prog(args)}: interrupted", file=sys.stderr)
        return 130


def _prog(args: argparse.Namespace) -> str:
    """``kejia CMD`` (``kejia CMD ACTION`` in a command group such as ``annotate``)."""
    action = getattr(args, "action", None)
    return f"kejia {args.command}" + (f" {action}" if isinstance(action, str) else "")


def _message(err: BaseException) -> str:
    """The error's message; an OSError as ``FILE: reason`` (never a bare ``[Errno 2]``)."""
    if isinstance(err, OSError) and err.strerror:
        files = [str(f) for f in (err.filename, err.filename2) if f is not None]
        return f"{' -> '.join(files)}: {err.strerror}" if files else err.strerror
    return str(err) or type(err).__name__
