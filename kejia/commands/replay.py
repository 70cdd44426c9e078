"""``kejia replay``: recordings through the pipeline, deterministically (``docs/replay.md``).

One recording: the transcript, plans and what was skipped, the digest of the outputs;
``-o`` writes the derived MCAP, ``--summary`` the JSON summary, ``--expect`` compares with
a golden summary (exit 1 with the differences), ``--update-golden`` rewrites it. Several
recordings (or ``--jobs``/``--ray``/``--table``): a batch, one row per recording, written
as Parquet and CSV.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import Any

NAME = "replay"
HELP = ("replay recordings through perception or ground truth, language, dialogue and "
        "planning; derived MCAP, JSON summary, golden checks, batches")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from replay.names import DEFAULT_KB_SOURCE, DEFAULT_SCHEDULE, KB_SOURCE_NAMES, SCHEDULE_NAMES

    parser.add_argument("recording", nargs="+", type=Path, metavar="REC",
                        help="MCAP files or folders; the files NAME_000.mcap, NAME_001.mcap, "
                             "... of a split recording are one recording")
    parser.add_argument("-o", "--output", type=Path, metavar="OUT.mcap",
                        help="write the derived MCAP (a folder in a batch; default: none)")
    parser.add_argument("--summary", type=Path, metavar="OUT.json",
                        help="write the JSON summary (a folder in a batch; default: none)")
    parser.add_argument("--start", "--from", dest="start", type=float, metavar="S",
                        help="start S seconds after the recording's start (default: 0)")
    parser.add_argument("--end", "--to", dest="end", type=float, metavar="S",
                        help="stop S seconds after the recording's start (default: the end)")
    parser.add_argument("--topics", metavar="T,T",
                        help="read only these topics (default: those the stages need)")
    parser.add_argument("--rate", type=float, metavar="K",
                        help="pace the replay at K times real time (default: as fast as "
                             "possible; outputs are the same at any rate)")
    parser.add_argument("--kb-source", "--kb", dest="kb",
                        choices=KB_SOURCE_NAMES, default=DEFAULT_KB_SOURCE,
                        help=f"where the knowledge base comes from (default {DEFAULT_KB_SOURCE})")
    parser.add_argument("--schedule", choices=SCHEDULE_NAMES, default=DEFAULT_SCHEDULE,
                        help="when the KB is computed: at each user turn (default), every N "
                             "frames, or when the scene changes")
    parser.add_argument("--every", type=int, default=1, metavar="N",
                        help="N of --schedule every (default 1: every frame)")
    from pipeline.planning.plan import Goal

    parser.add_argument("--goal", choices=[g.value for g in Goal], default=Goal.GIVE.value,
                        help="what the plan achieves with the fetched object (default give)")
    parser.add_argument("--planner", default="asp", metavar="NAME",
                        help="registered planner of the fetch goal: asp (clingo) or bfs "
                             "(exhaustive reference) (default asp)")
    parser.add_argument("--planner-option", action="append", default=[], metavar="KEY=VALUE",
                        help="an ASP planner option, e.g. prune=false (repeatable; default: "
                             "the planner's defaults)")
    parser.add_argument("--model", metavar="MODEL",
                        help="parser model (.json) or lexicon (.ccg) (default: seed lexicon)")
    parser.add_argument("--expect", type=Path, metavar="GOLDEN.json",
                        help="compare the summary with a golden one; exit 1 on a difference")
    parser.add_argument("--update-golden", action="store_true",
                        help="with --expect: rewrite the golden file with this run's summary")
    parser.add_argument("--skip-damaged", "--recover", dest="recover",
                        action="store_true",
                        help="replay what is intact of truncated or corrupt files")
    parser.add_argument("--merge", action="store_true",
                        help="treat all files given as one recording (default: split "
                             "recordings are grouped by name, other files are separate)")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="replay recordings on N worker processes; one recording: decode "
                             "ahead on a second thread (default 1)")
    parser.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                        help="replay recordings on a Ray cluster at ADDRESS (no address: a "
                             "local Ray)")
    parser.add_argument("--table", type=Path, metavar="STEM",
                        help="batch results as STEM.parquet and STEM.csv (default in a "
                             "batch: replay-results in the current folder)")
    parser.add_argument("--rerun", type=Path, metavar="OUT.rrd",
                        help="also log the sensors and every stage to a rerun file (one "
                             "recording; docs/viewing.md; default: none)")
    parser.add_argument("--quiet", action="store_true", help="print only the digest")


def _config(args: argparse.Namespace) -> Any:
    from kejia.commands._inputs import load_parser
    from pipeline.planning import Goal
    from replay.engine import ReplayConfig, planner_config
    from replay.player import Window

    topics = (frozenset(t.strip() for t in args.topics.split(",") if t.strip())
              if args.topics else None)
    return ReplayConfig(
        kb_source=args.kb, schedule=args.schedule, every_n=args.every, goal=Goal(args.goal),
        planner=args.planner, planner_config=planner_config(args.planner_option),
        window=Window(args.start, args.end), topics=topics,
        parser=load_parser(args.model) if args.model else None,
        parser_name=Path(args.model).name if args.model else "seed lexicon")


def run(args: argparse.Namespace) -> int:
    from replay.batch import group_recordings
    from replay.errors import ReplayError

    if args.update_golden and args.expect is None:
        raise ReplayError("--update-golden needs --expect GOLDEN.json (the file to rewrite)")
    config = _config(args)
    groups = group_recordings(args.recording, merge=args.merge)
    batch = len(groups) > 1 or args.ray is not None or args.table is not None
    if batch:
        return _batch(args, config, groups)
    return _single(args, config, groups[0][1])


def _single(args: argparse.Namespace, config: Any, files: tuple[Path, ...]) -> int:
    from kejia.progress import progress
    from recorder.atomic import atomic_output
    from replay.golden import compare_summaries, load_golden
    from replay.report import format_run
    from replay.run import replay_recording
    from replay.sinks import dumps_summary

    with contextlib.ExitStack() as stack:
        sinks: tuple[Any, ...] = ()
        source = None
        if args.rerun is not None:
            from replay.rerun_view import rerun_log

            sink, source = stack.enter_context(rerun_log(files, args.rerun, config))
            sinks = (sink,)
        with progress(None, "replay", quiet=args.quiet) as tick:
            result = replay_recording(files, config, derived_path=args.output,
                                      summary_path=args.summary, recover=args.recover,
                                      tick=tick, rate=args.rate, workers=args.jobs,
                                      sinks=sinks, source=source)
    for note in result.notes:
        print(f"kejia replay: recovered: {note}", file=sys.stderr)
    if not args.quiet:
        print(format_run(result))
    print(f"digest: {result.digest}")
    t = result.timings
    if "x_real_time" in t:
        print(f"replayed {t['recording_s']:.1f} s in {t['wall_s']:.2f} s "
              f"({t['x_real_time']:.1f}x real time)", file=sys.stderr)
    if args.expect is None:
        return 0
    if args.update_golden:
        with atomic_output(args.expect) as out:
            out.write(dumps_summary(result.summary))
        print(f"golden file {args.expect} written")
        return 0
    differences = compare_summaries(load_golden(args.expect), result.summary)
    if not differences:
        print(f"as expected: the outputs equal {args.expect}")
        return 0
    n = len(differences)
    print(f"kejia replay: {n} difference{'s' if n != 1 else ''} from {args.expect} "
          f"(golden -> now):", file=sys.stderr)
    for line in differences:
        print(f"  {line}", file=sys.stderr)
    return 1


def _batch(args: argparse.Namespace, config: Any, groups: list[tuple[str, tuple[Path, ...]]]
           ) -> int:
    from kejia.progress import progress
    from replay.batch import BatchJob, run_batch, write_table
    from replay.errors import ReplayError

    if args.expect is not None:
        raise ReplayError("--expect takes one recording (for a folder of golden files use "
                          "the pytest plugin, docs/replay.md)")
    for folder in (args.output, args.summary):
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
    jobs = [BatchJob(name, tuple(map(str, files)),
                     str(args.output / f"{name}.derived.mcap") if args.output else None,
                     str(args.summary / f"{name}.json") if args.summary else None,
                     args.recover)
            for name, files in groups]
    with progress(len(jobs), "replay", quiet=args.quiet) as tick:
        table = run_batch(jobs, config, workers=args.jobs, ray_address=args.ray, tick=tick)
    parquet, csv = write_table(table, args.table or Path("replay-results"))
    failed = 0
    for row in table.iter_rows(named=True):
        if row["status"] == "ok":
            print(f"ok     {row['recording']}  {row['digest']}  {row['turns']} turns, "
                  f"{row['groundings']} groundings, plans [{row['plan_lengths']}]")
        else:
            failed += 1
            print(f"error  {row['recording']}  {row['error']}")
    n = table.height
    print(f"{n - failed} of {n} recording{'s' if n != 1 else ''} replayed; table: {parquet}, "
          f"{csv}")
    return 1 if failed else 0
