"""``kejia plan``: the shortest grasp sequence that gets an object, with solver statistics.

The target is an object id or a sentence ("the food to the left of a drink"), resolved by
:func:`pipeline.planning.resolve_target`; it must denote exactly one object. The planner
comes from the registry by name; every plan is checked by the independent validator
before it is printed. ``--json`` prints the ``kejia.plan/1`` form (``docs/planning.md``),
the same bytes on every run; ``--timings`` adds the solver's times (a ``timings`` field,
or the end of the ``solver:`` line).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from kejia.commands._inputs import load_kb, load_parser

NAME = "plan"
HELP = "plan the grasps and put-downs that free an object (ASP on clingo)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from pipeline.planning import (
        DEFAULT_MEMORY_LIMIT_MB,
        MAX_HORIZON,
        MAX_MEMORY_LIMIT_MB,
        MAX_TIME_LIMIT_S,
        PLANNERS,
        Goal,
        check_memory_limit,
        check_time_limit,
    )

    parser.add_argument("--kb", required=True, metavar="KB.json",
                        help="knowledge base (kejia.kb/1 JSON), e.g. recordings/table1_kb.json")
    parser.add_argument("--target", required=True, metavar="ID|SENTENCE",
                        help='object id, or a description such as "the food to the left of '
                             'a drink" (parsed and grounded in the KB)')
    parser.add_argument("--model", metavar="FILE",
                        help="parser model (.json) or lexicon (.ccg) for a sentence target; "
                             "default: the seed lexicon")
    parser.add_argument("--goal", choices=[g.value for g in Goal], default=Goal.HOLD.value,
                        help="hold the target (default) or give it: hand it over to the user")
    parser.add_argument("--max-horizon", type=_horizon, default=None, metavar="N",
                        help="longest plan to look for (default: twice the movable objects; "
                             f"at most {MAX_HORIZON})")
    parser.add_argument("--planner", choices=sorted(PLANNERS), default="asp",
                        help="asp: clingo (default); bfs: exhaustive reference, small scenes")
    parser.add_argument("--time-limit", type=_number(check_time_limit), default=60.0,
                        metavar="S",
                        help="give up after S seconds of grounding and search (default 60; "
                             f"at most {MAX_TIME_LIMIT_S:.15g})")
    parser.add_argument("--memory-limit", type=_number(check_memory_limit),
                        default=DEFAULT_MEMORY_LIMIT_MB, metavar="MB",
                        help="refuse plans whose ground program (asp) or stored states (bfs) "
                             f"would take more than MB MiB (estimated; default "
                             f"{DEFAULT_MEMORY_LIMIT_MB:.15g}, at most {MAX_MEMORY_LIMIT_MB:.15g})")
    parser.add_argument("--no-prune", action="store_true",
                        help="let the planner move every object, not only the target's blockers")
    parser.add_argument("--no-bound", action="store_true",
                        help="start at horizon 0 instead of the blockers' lower bound")
    parser.add_argument("--json", action="store_true",
                        help="machine-readable JSON output (kejia.plan/1, no timings)")
    parser.add_argument("--timings", action="store_true",
                        help="also show the solver's times (they vary from run to run)")


def run(args: argparse.Namespace) -> int:
    import json

    from pipeline.planning import Goal, PlannerConfig, check_plan, make_planner, resolve_target

    kb = load_kb(args.kb)
    resolution = resolve_target(args.target, kb,
                                load_parser(args.model) if args.model else None)
    target = resolution.require()
    goal = Goal(args.goal)
    config = PlannerConfig(max_horizon=args.max_horizon, prune=not args.no_prune,
                           use_lower_bound=not args.no_bound, time_limit_s=args.time_limit,
                           memory_limit_mb=args.memory_limit)
    plan = make_planner(args.planner, config).plan(kb, target, goal)
    check_plan(kb, plan)
    name = kb.object(target).name
    query = None if resolution.is_id else resolution.to_json_dict()
    if args.json:
        out: dict[str, Any] = plan.to_json_dict(timings=args.timings)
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
        print(f"solver: {plan.stats.summary(timings=args.timings)}")
    return 0


def _number(check: Callable[[Any], float]) -> Callable[[str], float]:
    """An argparse type: a float that ``check`` (the planner's own validation) accepts."""

    def parse(text: str) -> float:
        from pipeline.planning import PlanningError

        try:
            value = float(text)
        except ValueError as err:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from err
        try:
            return check(value)
        except PlanningError as err:
            raise argparse.ArgumentTypeError(str(err)) from err

    return parse


def _horizon(text: str) -> int:
    """An argparse type: a horizon that :class:`PlannerConfig` accepts."""
    from pipeline.planning import PlannerConfig, PlanningError

    try:
        value = int(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"not a whole number of steps: {text!r}") from err
    try:
        PlannerConfig(max_horizon=value)
    except PlanningError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix("max_horizon ")) from err
    return value
