"""``kejia plan``: the shortest grasp sequence that gets an object, with solver statistics.

The target is an object id or a sentence ("the food to the left of a drink"), resolved by
:func:`pipeline.planning.resolve_target`; it must denote exactly one object. The planner
comes from the registry by name; every plan is checked by the independent validator
before it is printed. ``--json`` prints the ``kejia.plan/1`` form (``docs/planning.md``),
the same bytes on every run; ``--timings`` adds the solver's times (a ``timings`` field,
or the end of the ``solver:`` line).

``--placement`` plans in placement mode (``docs/planning.md``): every put-down names its
cell (or the object it is stacked on) and pose, within the table given by ``--table``
and the arm's reach; ``--target`` may be repeated (with ``--goal give``) and
``--restore`` puts every moved object back. ``--json`` then prints ``kejia.placed_plan/1``.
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
        PLACEMENT_PLANNERS,
        PLANNERS,
        Goal,
        check_memory_limit,
        check_time_limit,
    )

    parser.add_argument("--kb", required=True, metavar="KB.json",
                        help="knowledge base (kejia.kb/1 JSON), e.g. recordings/table1_kb.json")
    parser.add_argument("--target", required=True, metavar="ID|SENTENCE", action="append",
                        help='object id, or a description such as "the food to the left of '
                             'a drink" (parsed and grounded in the KB); repeat it with '
                             "--placement --goal give to hand over several objects")
    parser.add_argument("--model", metavar="FILE",
                        help="parser model (.json) or lexicon (.ccg) for a sentence target; "
                             "default: the seed lexicon")
    parser.add_argument("--goal", choices=[g.value for g in Goal], default=Goal.HOLD.value,
                        help="hold the target (default) or give it: hand it over to the user")
    parser.add_argument("--max-horizon", type=_horizon, default=None, metavar="N",
                        help="longest plan to look for (default: twice the movable objects; "
                             f"at most {MAX_HORIZON})")
    parser.add_argument("--planner", choices=sorted(set(PLANNERS) | set(PLACEMENT_PLANNERS)),
                        default="asp",
                        help="asp: clingo (default); bfs: exhaustive reference, small scenes "
                             "(paper mode); greedy: the baseline, astar: A* with an admissible "
                             "bound, portfolio: A* then clingo from A*'s bound (placement "
                             "mode)")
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
    place = parser.add_argument_group("placement mode")
    place.add_argument("--placement", action="store_true",
                       help="say where every removed object goes (needs geometry in the KB "
                            "and --table)")
    place.add_argument("--table", nargs=4, type=float, metavar=("X0", "X1", "Y0", "Y1"),
                       help="the table top's extent in base_link, metres (required with "
                            "--placement)")
    place.add_argument("--table-z", type=float, default=None, metavar="M",
                       help="table top height, metres (default: the lowest object bottom)")
    place.add_argument("--cell", type=float, default=0.12, metavar="M",
                       help="side of the put-down cells, metres (default 0.12)")
    place.add_argument("--robot", nargs=2, type=float, default=(0.0, 0.0), metavar=("X", "Y"),
                       help="the arm's shoulder in the table plane, metres (default 0 0)")
    place.add_argument("--reach", nargs=2, type=float, default=(0.30, 1.00),
                       metavar=("MIN", "MAX"),
                       help="the arm's planar reach from the shoulder, metres "
                            "(default 0.30 1.00)")
    place.add_argument("--no-stacking", action="store_true",
                       help="never put an object down on another one")
    place.add_argument("--restore", action="store_true",
                       help="put every moved object back at its place at the end")
    parser.add_argument("--json", action="store_true",
                        help="machine-readable JSON output (kejia.plan/1 or "
                             "kejia.placed_plan/1, no timings)")
    parser.add_argument("--timings", action="store_true",
                        help="also show the solver's times (they vary from run to run)")


def run(args: argparse.Namespace) -> int:
    import json

    from pipeline.planning import (
        PLANNERS,
        Goal,
        PlannerConfig,
        PlanningError,
        check_plan,
        make_planner,
        resolve_target,
    )

    if args.placement:
        return _run_placement(args)
    if len(args.target) != 1 or args.restore:
        raise PlanningError("several --target and --restore need --placement")
    kb = load_kb(args.kb)
    resolution = resolve_target(args.target[0], kb,
                                load_parser(args.model) if args.model else None)
    target = resolution.require()
    goal = Goal(args.goal)
    config = PlannerConfig(max_horizon=args.max_horizon, prune=not args.no_prune,
                           use_lower_bound=not args.no_bound, time_limit_s=args.time_limit,
                           memory_limit_mb=args.memory_limit)
    if args.planner not in PLANNERS:
        raise PlanningError(f"planner {args.planner!r} plans in placement mode only "
                            "(--placement)")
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


def _run_placement(args: argparse.Namespace) -> int:
    import json

    from pipeline.planning import (
        PLACEMENT_PLANNERS,
        PlacementGoal,
        PlannerConfig,
        PlanningError,
        Workspace,
        check_placed_plan,
        make_placement_planner,
        resolve_target,
    )

    if args.table is None:
        raise PlanningError("--placement needs the table's extent: --table X0 X1 Y0 Y1 "
                            "(metres, base_link)")
    if args.planner not in PLACEMENT_PLANNERS:
        raise PlanningError(f"planner {args.planner!r} has no placement mode (use "
                            f"{' or '.join(sorted(PLACEMENT_PLANNERS))})")
    ws = Workspace(table_x=tuple(args.table[:2]), table_y=tuple(args.table[2:]),
                   table_z=args.table_z, cell_m=args.cell, robot_xy=tuple(args.robot),
                   reach_min_m=args.reach[0], reach_max_m=args.reach[1],
                   stacking=not args.no_stacking)
    kb = load_kb(args.kb)
    parser = load_parser(args.model) if args.model else None
    resolutions = [resolve_target(t, kb, parser) for t in args.target]
    goal = PlacementGoal.of([r.require() for r in resolutions], args.goal, args.restore)
    config = PlannerConfig(max_horizon=args.max_horizon, time_limit_s=args.time_limit,
                           memory_limit_mb=args.memory_limit)
    plan = make_placement_planner(args.planner, ws, config).plan(kb, goal)
    check_placed_plan(kb, ws, plan)
    if args.json:
        out: dict[str, Any] = plan.to_json_dict(timings=args.timings)
        out["target_names"] = [kb.object(t).name for t in goal.targets]
        out["workspace"] = ws.to_json_dict()
        out["valid"] = True
        print(json.dumps(out, indent=2, ensure_ascii=False))
        return 0
    names = ", ".join(f"{t} ({kb.object(t).name})" for t in goal.targets)
    what = "hold" if goal.goal.value == "hold" else "hand over"
    print(f"targets {names}; goal: {what}" + (", then restore the scene" if goal.restore
                                              else ""))
    print(f"plan ({plan.cost}, validated): {plan}")
    for step in plan.steps:
        where = "" if step.pose is None else (
            f"  {step.location:<12} ({step.pose[0]:.3f}, {step.pose[1]:.3f}, "
            f"{step.pose[2]:.3f})")
        print(f"  {step.step:>3}  {step.action.value:<8} {step.object_id:>4}  "
              f"{kb.object(step.object_id).name:<16}{where}")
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
