"""``kejia annotate serve DS/``: the annotation web tool on one dataset folder.

Not a top-level command: the ``annotate`` group mounts it. It runs until interrupted
(Ctrl-C); the tool is :mod:`annotate.server`, documented in ``docs/annotation.md``.
"""

from __future__ import annotations

import argparse

from kejia.commands._inputs import load_parser

NAME = "serve"
HELP = "serve the annotation web tool on a dataset folder (runs until Ctrl-C)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from annotate.server import DEFAULT_HOST, DEFAULT_PORT

    parser.add_argument("dataset", metavar="DS",
                        help="the annotation dataset folder (from 'kejia annotate extract')")
    parser.add_argument("--host", default=DEFAULT_HOST,
                        help=f"address to listen on (default {DEFAULT_HOST}: this machine "
                             "only; the tool has no log-in, so listen wider only on a "
                             "trusted network)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT,
                        help=f"TCP port (default {DEFAULT_PORT}; 0: any free port)")
    parser.add_argument("--model", metavar="FILE",
                        help="parser model (.json) or lexicon (.ccg) that proposes logical "
                             "forms (default: the seed lexicon)")


def run(args: argparse.Namespace) -> int:
    import sys

    from annotate.server import serve

    if not 0 <= args.port <= 65535:
        from annotate.server import ServerError

        raise ServerError(f"--port must be in 0..65535, got {args.port}")
    serve(args.dataset, args.host, args.port, load_parser(args.model),
          announce=lambda line: print(line, file=sys.stderr, flush=True))
    return 0
