"""``kejia demo``: the paper's worked example on a recording (the embedded sample).

A thin use of the replay (:func:`replay.run.replay_recording`): the knowledge base, the
recorded dialogue replied to turn by turn (recorded robot lines beside the replies given
now), the plan of the fetch goal, validated. The knowledge base comes from perception of
the recorded sensors by default (and the demo says where it differs from the ground
truth's); ``--ground-truth`` takes the simulation's ground truth instead.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

NAME = "demo"
HELP = ("the paper's worked example on a recording: knowledge base, the recorded dialogue, "
        "the plan")
DEMO_KB_SOURCE = "perception"
"""The demo perceives the recorded sensors (the replay's own default is the ground truth)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from replay.names import KB_SOURCE_NAMES

    parser.add_argument("recording", nargs="*", type=Path,
                        help="MCAP file(s) of one recording (default: the sample table1.mcap, "
                             "looked up in $KEJIA_RECORDINGS, ./recordings, then the "
                             "checkout's recordings/)")
    from pipeline.planning.plan import Goal

    parser.add_argument("--goal", choices=[g.value for g in Goal], default=Goal.GIVE.value,
                        help="what the plan achieves with the fetched object (default give)")
    parser.add_argument("--kb-source", "--kb", dest="kb",
                        choices=KB_SOURCE_NAMES, default=DEMO_KB_SOURCE,
                        help=f"where the knowledge base comes from (default {DEMO_KB_SOURCE}: "
                             "the recorded sensors, compared with the ground truth)")
    parser.add_argument("--ground-truth", dest="kb", action="store_const",
                        const="ground-truth", help="the same as --kb-source ground-truth")
    parser.add_argument("--skip-damaged", "--recover", dest="recover", action="store_true",
                        help="use what is intact of truncated or corrupt files and say what "
                             "was skipped (default: a damaged file is an error)")
    parser.add_argument("--json", action="store_true", help="machine-readable output")


def run(args: argparse.Namespace) -> int:
    from pipeline.kb import KnowledgeBase, Relation
    from pipeline.planning import Goal
    from replay.engine import ReplayConfig
    from replay.outputs import KBOutput, PlanOutput
    from replay.run import replay_recording
    from replay.sample import sample_recording

    paths = args.recording or [sample_recording()]
    run_ = replay_recording(paths, ReplayConfig(kb_source=args.kb, goal=Goal(args.goal)),
                            recover=args.recover)
    for note in run_.notes:
        print(f"kejia demo: recovered: {note}", file=sys.stderr)
    s = run_.summary
    kbs = run_.result.of(KBOutput)
    kb: KnowledgeBase | None = kbs[-1].kb if kbs else None
    plans = run_.result.of(PlanOutput)
    plan = plans[-1] if plans else None
    if args.json:
        print(json.dumps({
            "recording": [str(p) for p in paths],
            "metadata": dict(run_.result.metadata),
            "kb_source": args.kb,
            "kb": None if kb is None else kb.to_json_dict(),
            "dialogue": [_turn_json(t) for t in s["turns"]],
            "plan": None if plan is None or plan.plan is None else str(plan.plan),
            "plan_steps": None if plan is None or plan.plan is None else len(plan.plan),
            "skipped": s["skips"],
            "recovered": list(run_.notes),
            "digest": run_.digest,
        }, indent=2, ensure_ascii=False))
        return 0
    meta = run_.result.metadata
    print(f"recording: {', '.join(map(str, paths))}")
    if meta:
        print(f"  robot {meta.get('robot', '?')}, scene {meta.get('scene', '?')}, "
              f"session {meta.get('session', '?')}")
    where = "the ground truth" if args.kb == "ground-truth" else args.kb
    if kb is None:
        print(f"\nno knowledge base from {where}")
    else:
        print(f"\nknowledge base from {where} ({len(kb.objects)} objects):")
        for o in kb.objects:
            rows = "; ".join(f"{r.value}: {{{', '.join(map(str, sorted(kb.related(o.id, r))))}}}"
                             for r in Relation if kb.related(o.id, r))
            print(f"  {o.id} ({o.name}) {', '.join(o.categories)}  {rows}")
    if kb is not None and args.kb != "ground-truth":
        _compare_with_ground_truth(paths, kbs[-1].stamp_ns, kb, args.recover)
    print("\ndialogue (U: recorded user turn, R: reply now, rec: recorded reply):")
    for t in s["turns"]:
        print(f"  U: {t['user']}")
        print(f"  R: {t['reply']}")
        rec = t["recorded_reply"]
        if rec is not None and _norm(rec) != _norm(t["reply"]):
            print(f"     (rec: {rec})")
    for skip in s["skips"]:
        print(f"  skipped: {skip['stage']}: {skip['reason']}")
    if plan is None:
        print("\nno object was confirmed: nothing to plan")
        return 0
    if plan.plan is None:
        print(f"\nno plan for {plan.target}: {plan.error}")
        return 1
    print(f"\nplan ({plan.goal.value} {plan.target}, {len(plan.plan)} steps, validated):")
    print(f"  {plan.plan}")
    if plan.plan.stats is not None:
        print(f"  solver: {plan.plan.stats.summary()}")
    return 0


def _compare_with_ground_truth(paths: list[Path], stamp_ns: int, kb: Any,
                               recover: bool) -> None:
    from replay.golden import kb_differences
    from replay.kbsource import GroundTruthSource
    from replay.reader import open_recording

    with open_recording(*paths, skip_damaged=recover) as rec:
        truth = GroundTruthSource().kb_at(rec, stamp_ns)
    if truth is None:
        return
    differences = kb_differences(truth, kb)
    if not differences:
        print("  (the same objects and relations as the ground truth's KB)")
        return
    n = len(differences)
    print(f"  where it differs from the ground truth's KB ({n} difference{'s' if n != 1 else ''},"
          " ground truth -> perception):")
    for line in differences:
        print(f"    {line}")


def _turn_json(t: dict[str, Any]) -> dict[str, Any]:
    keys = ("log_ns", "user", "asr_confidence", "recorded_reply", "turn", "reply", "act",
            "user_act", "lf", "candidates", "candidate_names", "goal", "not_understood")
    return {k: t.get(k) for k in keys}


def _norm(text: str) -> str:
    """Replies compare equal whatever their case and final punctuation."""
    return " ".join(text.lower().rstrip(" .!?").split())
