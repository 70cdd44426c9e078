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

from annotate.errors import AnnotateError
from kejia import __version__
from kejia.commands import add_subcommands
from pipeline.errors import PipelineError
from recorder.errors import RecorderError
from replay.errors import ReplayError
from sim.errors import SimError

__all__ = ["COMMANDS", "build_parser", "main"]

# Sub-command name -> module. The order is the order of ``kejia --help``.
COMMANDS: dict[str, str] = {
    "record": "kejia.commands.record",
    "info": "kejia.commands.info",
    "recover": "kejia.commands.recover",
    "parse": "kejia.commands.parse",
    "ground": "kejia.commands.ground",
    "chat": "kejia.commands.chat",
    "plan": "kejia.commands.plan",
    "annotate": "kejia.commands.annotate",
    "demo": "kejia.commands.demo",
}

_HANDLED = (RecorderError, SimError, PipelineError, ReplayError, AnnotateError, OSError)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="kejia", description="Record, replay, annotate and debug KeJia sessions.")
    parser.add_argument("--version", action="version", version=f"kejia {__version__}")
    add_subcommands(parser, COMMANDS, dest="command", metavar="COMMAND", run_attr="_run")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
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
    except _HANDLED as err:
        print(f"kejia {args.command}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"kejia {args.command}: interrupted", file=sys.stderr)
        return 130
