"""``kejia plan``: the shortest grasp sequence that gets an object, with solver statistics.

The target is an object id or a sentence ("the food to the left of a drink"), which is
parsed and grounded in the KB first; it must denote exactly one object. Every plan is
replayed by the independent validator before it is printed. ``--json`` prints the
``kejia.plan/1`` form (``docs/planning.md``).
"""

from __future__ import annotations

import argparse
import re
from typing import Any

from kejia.commands._inputs import load_kb

NAME = "plan"
HELP = "plan the grasps and put-downs that free an object (ASP on clingo)"

_ID = re.compile(r"[+-]?\d+")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--kb", required=True, metavar="KB.json",
                        help="knowledge base (kejia.kb/1 JSON), e.g. recordings/table1_kb.json")
    parser.add_argument("--target", required=True, metavar="ID|SENTENCE",
                        help='object id, or a description such as "the food to the left of '
                             'a drink" (parsed and grounded in the KB)')
    parser.add_argument("--goal", choices=("hold", "give"), default="hold",
                        help="hold the target (default) or hand it over to the user")
    parser.add_argument("--max-horizon", type=int, default=None, metavar="N",
                        help="longest plan to look for (default: twice the movable objects)")
    parser.add_argument("--planner", choices=("asp", "bfs"), default="asp",
                        help="asp: clingo (default); bfs: exhaustive reference, small scenes")
    parser.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                        help="give up a solver call after S seconds (default 60)")
    parser.add_argument("--no-prune", action="store_true",
                        help="let the planner move every object, not only the target's blockers")
    parser.add_argument("--no-bound", action="store_true",
                        help="start at horizon 0 instead of the blockers' lower bound")
    parser.add_argument("--json", action="store_true", help="machine-readable JSON output")


def run(args: argparse.Namespace) -> int:
    import json

    from pipeline.planning import AspPlanner, BfsPlanner, Goal, PlannerConfig, check_plan

    kb = load_kb(args.kb)
    target, query = _resolve_target(args.target, kb)
    goal = Goal(args.goal)
    planner: AspPlanner | BfsPlanner
    if args.planner == "bfs":
        planner = BfsPlanner()
    else:
        planner = AspPlanner(PlannerConfig(
            max_horizon=args.max_horizon, prune=not args.no_prune,
            use_lower_bound=not args.no_bound, time_limit_s=args.time_limit))
    plan = planner.plan(kb, target, goal)
    check_plan(kb, plan)
    name = kb.object(target).name
    if args.json:
        out: dict[str, Any] = plan.to_json_dict()
        out["target_name"] = name
        out["valid"] = True
        if query is not None:
            out["query"] = query
        print(json.dumps(out, indent=2, ensure_ascii=False))
        return 0
    what = "hold" if goal is Goal.HOLD else "hand over"
    head = f"target {target} ({name})"
    if query is not None:
        head += f" for {query['text']!r} (logical form {query['lf']})"
    print(f"{head}; goal: {what} it")
    print(f"plan ({len(plan)} steps, validated): {plan}")
    for step in plan.steps:
        print(f"  {step.step:>3}  {step.action.value:<8} {step.object_id:>4}  "
              f"{kb.object(step.object_id).name}")
    if plan.stats is not None:
        print(f"solver: {plan.stats.summary()}")
    return 0


def _resolve_target(text: str, kb: Any) -> tuple[int, dict[str, Any] | None]:
    """The target id, and the parsed query when ``text`` is a sentence."""
    if _ID.fullmatch(text.strip()):
        return int(text), None
    from pipeline.grounding import ground
    from pipeline.language.parser import SemanticParser
    from pipeline.planning import TargetResolutionError

    parses = SemanticParser.default().parse(text)
    if not parses:
        raise TargetResolutionError(
            f"could not parse the target description {text!r}; give an object id or a "
            "phrase such as 'the food to the left of a drink'")
    best = parses[0]
    ids = tuple(sorted(ground(best.lf, kb)))
    if not ids:
        raise TargetResolutionError(
            f"no object matches {text!r} (logical form {best.lf_text}) in the knowledge base")
    if len(ids) > 1:
        listed = ", ".join(f"{i} ({kb.object(i).name})" for i in ids)
        raise TargetResolutionError(
            f"{text!r} matches {len(ids)} objects: {listed}; say which one "
            "(e.g. give its id or a more precise description)", ids)
    return ids[0], {"text": text, "lf": best.lf_text, "candidates": list(ids)}
