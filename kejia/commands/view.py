"""``kejia view REC...``: a recording and every stage of the pipeline in rerun.

``--save OUT.rrd`` writes a rerun file, ``--serve`` serves the web viewer (for a robot
without a screen), ``--connect ADDR`` sends to a running viewer; with none of them a
native viewer is spawned (needs a display). ``--foxglove`` serves the replay to the
Foxglove app over its WebSocket protocol instead. ``docs/viewing.md`` lists the entity
paths and topics.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

NAME = "view"
HELP = ("show a recording and every stage of the pipeline in rerun (spawn the viewer, save "
        "an .rrd file, serve the web viewer or connect to a running one) or serve it live "
        "to Foxglove")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from replay.kbsource import DEFAULT_KB_SOURCE, DEFAULT_SCHEDULE, KB_SOURCES, SCHEDULES

    parser.add_argument("recording", nargs="+", type=Path, metavar="REC",
                        help="MCAP files or folders of one recording (split parts included)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--save", type=Path, metavar="OUT.rrd",
                       help="write the log to a rerun file (default: spawn a viewer)")
    where.add_argument("--serve", action="store_true",
                       help="serve the web viewer on --web-port and keep serving until "
                            "Ctrl-C (default: spawn a viewer)")
    where.add_argument("--connect", nargs="?", const="", default=None, metavar="ADDR",
                       help="send to a running viewer (default address "
                            "rerun+http://127.0.0.1:GRPC_PORT/proxy)")
    where.add_argument("--foxglove", action="store_true",
                       help="serve the replay (recorded and derived topics) to the Foxglove "
                            "app over the Foxglove WebSocket protocol on --host:--port, paced "
                            "at --rate, until it has been served or Ctrl-C (default: rerun)")
    # replay.foxglove_server's DEFAULT_HOST and DEFAULT_PORT (not imported: it loads the SDK)
    parser.add_argument("--host", default="127.0.0.1",
                        help="address --foxglove binds (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8765,
                        help="port of --foxglove (default 8765; 0: the OS chooses)")
    parser.add_argument("--rate", type=float, default=1.0, metavar="K",
                        help="--foxglove paces at K times real time (default 1; 0: as fast "
                             "as possible)")
    parser.add_argument("--no-wait", action="store_true",
                        help="--foxglove starts at once instead of waiting for a client to "
                             "subscribe (default: wait)")
    parser.add_argument("--start", "--from", dest="start", type=float, metavar="S",
                        help="the replay's window starts S seconds after the recording's "
                             "start (with --foxglove, also the messages served; default 0)")
    parser.add_argument("--end", "--to", dest="end", type=float, metavar="S",
                        help="the window ends S seconds after the recording's start "
                             "(default: the end)")
    parser.add_argument("--web-port", type=int, default=9090, metavar="PORT",
                        help="HTTP port of --serve (default 9090)")
    parser.add_argument("--grpc-port", type=int, default=9876, metavar="PORT",
                        help="gRPC port of the viewer (default 9876)")
    parser.add_argument("--kb-source", "--kb", dest="kb",
                        choices=tuple(KB_SOURCES), default=DEFAULT_KB_SOURCE,
                        help=f"where the replay's KB comes from (default {DEFAULT_KB_SOURCE}); "
                             "perception is shown either way")
    parser.add_argument("--schedule", choices=tuple(SCHEDULES), default=DEFAULT_SCHEDULE,
                        help=f"when the KB is computed (default {DEFAULT_SCHEDULE})")
    parser.add_argument("--every", type=int, default=1, metavar="N",
                        help="N of --schedule every (default 1)")
    parser.add_argument("--no-perception", action="store_true",
                        help="with --kb-source ground-truth: do not run perception to show it "
                             "(default: run it)")
    parser.add_argument("--no-timings", action="store_true",
                        help="leave out perception's per-stage timings, the only values "
                             "that differ between runs (default: log them)")


def _config(args: argparse.Namespace) -> Any:
    from replay.engine import ReplayConfig
    from replay.player import Window

    return ReplayConfig(kb_source=args.kb, schedule=args.schedule, every_n=args.every,
                        window=Window(args.start, args.end))


def _foxglove(args: argparse.Namespace, files: list[Path], config: Any) -> int:
    from kejia.progress import progress
    from replay.foxglove_server import FoxgloveReplay

    with progress(None, "view") as tick, FoxgloveReplay(
            files, config, host=args.host, port=args.port, rate=args.rate, tick=tick) as fx:
        url = f"ws://{args.host}:{fx.port}"
        print(f"serving {url} to Foxglove (open a connection to it; "
              f"layout: docs/foxglove/kejia.json); "
              + ("publishing" if args.no_wait else "waiting for a client") + "; Ctrl-C stops",
              file=sys.stderr)
        served = fx.play(wait=not args.no_wait)
        fx.stop(drain_s=0.5)
    n = served.total
    print(f"served {n} message{'s' if n != 1 else ''} on {len(served.counts)} "
          f"topic{'s' if len(served.counts) != 1 else ''} at {url}")
    return 0


def run(args: argparse.Namespace) -> int:
    from kejia.progress import progress
    from replay.batch import group_recordings

    files = group_recordings(args.recording, merge=True)[0][1]
    config = _config(args)
    if args.foxglove:
        return _foxglove(args, list(files), config)
    from replay.rerun_view import live_view, write_rrd

    options = {"perceive": not args.no_perception, "timings": not args.no_timings}
    with progress(None, "view") as tick:
        if args.save is not None:
            result = write_rrd(files, args.save, config, tick=tick, **options)
            where = str(args.save)
        else:
            mode = "serve" if args.serve else "connect" if args.connect is not None else "spawn"
            result, where = live_view(files, mode, config, address=args.connect or None,
                                      web_port=args.web_port, grpc_port=args.grpc_port,
                                      tick=tick, **options)
    n = sum(result.counts.values())
    print(f"logged {n} item{'s' if n != 1 else ''} on {len(result.counts)} entities to "
          f"{where} (recording id {result.recording_id})")
    if args.serve:
        print("serving; Ctrl-C stops", file=sys.stderr)
        while True:
            time.sleep(3600)
    return 0
