"""``kejia demo``: the paper's worked example on a recording (the embedded sample)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

NAME = "demo"
HELP = ("the paper's worked example on a recording: knowledge base from the ground truth, "
        "the recorded dialogue, the plan")

DEFAULT_RECORDING = Path(__file__).resolve().parents[2] / "recordings" / "table1.mcap"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("recording", nargs="*", type=Path,
                        help=f"MCAP file(s) of one recording (default: {DEFAULT_RECORDING.name} "
                             "in recordings/)")
    parser.add_argument("--goal", choices=("hold", "give"), default="give",
                        help="what the plan achieves with the fetched object (default give)")
    parser.add_argument("--json", action="store_true", help="machine-readable output")


def run(args: argparse.Namespace) -> int:
    from pipeline.kb import Relation
    from pipeline.planning import Goal
    from replay.reader import open_recording
    from replay.walkthrough import walk

    paths = args.recording or [DEFAULT_RECORDING]
    with open_recording(*paths) as rec:
        result = walk(rec, goal=Goal(args.goal))
    kb = result.kb
    if args.json:
        print(json.dumps({
            "recording": [str(p) for p in paths],
            "metadata": dict(result.metadata),
            "kb": kb.to_json_dict(),
            "dialogue": [{"log_ns": ex.log_ns, "user": ex.user.text,
                          "asr_confidence": ex.user.confidence,
                          "recorded_reply": ex.recorded_reply, **ex.reply.to_json(kb)}
                         for ex in result.exchanges],
            "plan": None if result.plan is None else str(result.plan),
            "plan_steps": None if result.plan is None else len(result.plan),
        }, indent=2))
        return 0
    meta = result.metadata
    print(f"recording: {', '.join(map(str, paths))}")
    if meta:
        print(f"  robot {meta.get('robot', '?')}, scene {meta.get('scene', '?')}, "
              f"session {meta.get('session', '?')}")
    print(f"\nknowledge base from the ground truth ({len(kb.objects)} objects):")
    for o in kb.objects:
        rows = "; ".join(f"{r.value}: {{{', '.join(map(str, sorted(kb.related(o.id, r))))}}}"
                         for r in Relation if kb.related(o.id, r))
        print(f"  {o.id} ({o.name}) {', '.join(o.categories)}  {rows}")
    print("\ndialogue (U: recorded user turn, R: reply now, rec: recorded reply):")
    for ex in result.exchanges:
        print(f"  U: {ex.user.text}")
        print(f"  R: {ex.reply.text}")
        if ex.recorded_reply is not None and _norm(ex.recorded_reply) != _norm(ex.reply.text):
            print(f"     (rec: {ex.recorded_reply})")
    if result.plan is None:
        print("\nno object was confirmed: nothing to plan")
        return 0
    stats = result.plan.stats
    print(f"\nplan ({result.goal.value} {result.plan.target}, {len(result.plan)} steps, "
          "validated):")
    print(f"  {result.plan}")
    if stats is not None:
        print(f"  solver: {stats.planner}, horizon {stats.horizon} (lower bound "
              f"{stats.lower_bound}), {stats.relevant} relevant objects, "
              f"{stats.solver_calls} solver call(s), {stats.atoms} atoms, {stats.rules} rules, "
              f"{stats.total_time_s * 1000:.1f} ms")
    return 0


def _norm(text: str) -> str:
    """Replies compare equal whatever their case and final punctuation."""
    return " ".join(text.lower().rstrip(" .!?").split())
