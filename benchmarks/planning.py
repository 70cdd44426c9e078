"""Benchmark: the ASP planner against pyperplan's optimal search, by scene size.

    .venv/bin/python benchmarks/planning.py [--sizes 10 20 40 80 160] [--cap 20]
                                            [--heuristic lmcut] [--repeat 3] [--json]
                                            [--no-symmetry]

Two scene families (``tests/pipeline/planning/synthetic.py``, seeded): ``random`` (a random
blocking DAG; the target is the object with the most transitive blockers) and ``wide``
(the target directly behind the ``n - 1`` other objects). Each scene is solved

- by :class:`~pipeline.planning.AspPlanner` (KB to validated plan: facts, incremental
  grounding, solving; best of ``--repeat`` runs), and
- by pyperplan (A* with an admissible heuristic, ``lmcut`` by default, so its plans are
  optimal too) on an equivalent STRIPS encoding of the same scene: one ``grasp-X`` /
  ``putdown-X`` (and ``give-T``) operator per object, ``grasp-X`` needing an empty hand,
  ``X`` on the table and ``moved-Y`` for every ``Y`` that blocks ``X`` in the KB (a
  relation ``behind(X, Y)`` or ``above(Y, X)`` holds exactly until ``Y`` is first
  grasped). Timed from the PDDL files: parsing, grounding (with pyperplan's own relevance
  analysis), heuristic set-up and search; in-process, stopped after ``--cap`` seconds.

Both plan lengths are compared (they must be equal when pyperplan finishes) and every
ASP plan is checked by the validator. Times are wall-clock milliseconds on this machine.

Placement mode (``--placement``, ``docs/planning.md``):

    .venv/bin/python benchmarks/planning.py --placement [--sizes 5 10 20 30 40]
                                            [--cap 60] [--pyperplan] [--json]

solves the seeded ``growing`` and ``crowded`` tables of
``tests/pipeline/planning/tables.py`` (and the greedy trap) with clingo
(:class:`~pipeline.planning.PlacementPlanner`: time to the first plan and to the proof of
optimality), Fast Downward (A* with LM-cut, optimal; and LAMA's first plan, both through
the ``up-fast-downward`` wheel's driver on the PDDL writer's files, wall time including
its translator) and the greedy baseline, each stopped after ``--cap`` seconds, and
reports plan length and cost (actions, arm travel in mm). Every plan is checked
geometrically; the run fails if clingo's proven optimum and Fast Downward's differ.

Crowded tables where the greedy baseline blocks itself (``--blocked``):

    .venv/bin/python benchmarks/planning.py --blocked [--sizes 20 30 40] [--per-size 2]
                                            [--seed 0] [--cap 30] [--json]

takes, for each size, the first ``--per-size`` seeds from ``--seed`` on whose
``crowded_table`` makes the greedy baseline block itself, and solves each with the A*
planner (:class:`~pipeline.planning.SearchPlacementPlanner`), clingo and the portfolio
of both (:class:`~pipeline.planning.PortfolioPlacementPlanner`: A* for three quarters of
the cap, then clingo from A*'s proven bound), each stopped after ``--cap`` seconds: time to
the first plan and to the proof (wall) and the planner's CPU time, cost, whether it is
proven optimal (else the bound the search had proven), whether the validator passes it
and whether the simulator executes it (``sim.execute_placed``) with the target held at the
end. The run fails if two proven optima differ.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from pipeline.kb import KnowledgeBase  # noqa: E402
from pipeline.planning import (  # noqa: E402
    AspPlanner,
    BlockingGraph,
    Goal,
    PlannerConfig,
    check_plan,
)
from tests.pipeline.planning.external import TimeCapExceeded, time_cap  # noqa: E402
from tests.pipeline.planning.synthetic import Scene, random_scene, wide_scene  # noqa: E402

SIZES = (10, 20, 40, 80, 160)


def strips(kb: KnowledgeBase, target: int, goal: Goal) -> tuple[str, str]:
    """The PDDL domain and problem of planning ``goal`` for ``target`` in ``kb``."""
    graph = BlockingGraph.from_kb(kb)
    ids = kb.ids
    preds = ["(handempty)"] + [f"({p}-{i})" for i in ids for p in ("moved", "holding", "ontable")]
    if goal is Goal.GIVE:
        preds.append(f"(given-{target})")
    ops = []
    for x in ids:
        need = " ".join(f"(moved-{y})" for y in sorted(graph.direct(x)))
        ops.append(f"  (:action grasp-{x} :parameters ()\n"
                   f"    :precondition (and (handempty) (ontable-{x}) {need})\n"
                   f"    :effect (and (holding-{x}) (moved-{x}) (not (handempty)) "
                   f"(not (ontable-{x}))))")
        ops.append(f"  (:action putdown-{x} :parameters ()\n"
                   f"    :precondition (and (holding-{x}))\n"
                   f"    :effect (and (handempty) (ontable-{x}) (not (holding-{x}))))")
    if goal is Goal.GIVE:
        ops.append(f"  (:action give-{target} :parameters ()\n"
                   f"    :precondition (and (holding-{target}))\n"
                   f"    :effect (and (given-{target}) (handempty) (not (holding-{target}))))")
    domain = ("(define (domain kejia-grasping)\n  (:requirements :strips)\n"
              f"  (:predicates {' '.join(preds)})\n" + "\n".join(ops) + "\n)\n")
    init = " ".join(["(handempty)", *(f"(ontable-{i})" for i in ids)])
    want = f"(holding-{target})" if goal is Goal.HOLD else f"(given-{target})"
    problem = (f"(define (problem fetch-{target}) (:domain kejia-grasping)\n  (:objects)\n"
               f"  (:init {init})\n  (:goal (and {want})))\n")
    return domain, problem


@dataclass(frozen=True, slots=True)
class Row:
    family: str
    objects: int
    blockers: int
    optimum: int
    asp_ms: float
    solve_ms: float  # clingo's search; the rest of asp_ms is grounding and preprocessing
    atoms: int
    pyperplan_ms: float | None  # None: stopped at the cap
    pyperplan_length: int | None

    @property
    def speedup(self) -> float | None:
        return None if self.pyperplan_ms is None else self.pyperplan_ms / self.asp_ms


def run_asp(scene: Scene, goal: Goal, repeat: int,
            config: PlannerConfig | None = None) -> tuple[float, float, int, int]:
    """Best wall time (ms) of ``repeat`` runs, its solve time (ms), plan length, atoms."""
    best = float("inf")
    solve = 0.0
    length = atoms = 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        plan = AspPlanner(config).plan(scene.kb, scene.target, goal)
        elapsed = time.perf_counter() - t0
        check_plan(scene.kb, plan)
        if elapsed < best:
            best = elapsed
            solve = plan.stats.solve_time_s if plan.stats else 0.0
        length = len(plan)
        atoms = plan.stats.atoms if plan.stats else 0
    return best * 1e3, solve * 1e3, length, atoms


def run_pyperplan(scene: Scene, goal: Goal, heuristic: str, cap_s: float,
                  workdir: Path) -> tuple[float | None, int | None]:
    from pyperplan.planner import HEURISTICS, search_plan
    from pyperplan.search import astar_search, breadth_first_search

    domain, problem = strips(scene.kb, scene.target, goal)
    d, p = workdir / "domain.pddl", workdir / "problem.pddl"
    d.write_text(domain)
    p.write_text(problem)
    search = breadth_first_search if heuristic == "bfs" else astar_search
    heur = None if heuristic == "bfs" else HEURISTICS[heuristic]
    t0 = time.perf_counter()
    try:
        with time_cap(cap_s):
            solution = search_plan(str(d), str(p), search, heur)
    except TimeCapExceeded:
        return None, None
    elapsed = (time.perf_counter() - t0) * 1e3
    return elapsed, (len(solution) if solution is not None else None)


@dataclass(frozen=True, slots=True)
class PlacementRow:
    family: str
    objects: int
    planner: str
    first_s: float | None    # time to the first plan (None: none within the cap)
    proven_s: float | None   # time to the proof of optimality (None: not proven)
    actions: int | None
    travel_mm: int | None
    status: str


def _placement_rows(scene: Any, cap: float, pyperplan: bool) -> list[PlacementRow]:
    from pipeline.planning import (
        GreedyPlacementPlanner,
        PlacementGoal,
        PlacementPlanner,
        PlacementProblem,
        PlanningError,
        check_placed_plan,
    )
    from tests.pipeline.planning.external import solve_fd, solve_pyperplan

    n = len(scene.kb.objects)
    problem = PlacementProblem.build(scene.kb, scene.workspace, PlacementGoal.of(scene.target))
    rows = []

    def row(planner: str, first: float | None, proven: float | None, p: Any,
            status: str) -> PlacementRow:
        if p is not None:
            check_placed_plan(scene.kb, scene.workspace, p)
        return PlacementRow(scene.family, n, planner, first, proven,
                            None if p is None else p.cost.actions,
                            None if p is None else p.cost.travel_mm, status)

    t0 = time.perf_counter()
    try:
        p = PlacementPlanner(scene.workspace, PlannerConfig(time_limit_s=cap)).solve(problem)
        assert p.stats is not None
        rows.append(row("clingo", p.stats.first_plan_s, p.stats.optimal_s, p,
                        "optimal" if p.stats.proven_optimal else "not proven"))
    except PlanningError as err:
        rows.append(row("clingo", None, None, None, type(err).__name__))
    for engine in ("fd-opt", "lama"):
        r = solve_fd(problem, engine, time_limit_s=cap)
        rows.append(row(engine, r.seconds if r.plan else None,
                        r.seconds if r.plan and r.optimal else None, r.plan, r.status))
    t0 = time.perf_counter()
    try:
        g = GreedyPlacementPlanner(scene.workspace).solve(problem)
        rows.append(row("greedy", time.perf_counter() - t0, None, g, "solved"))
    except PlanningError as err:
        rows.append(row("greedy", None, None, None,
                        "blocked itself" if "blocked itself" in str(err) else type(err).__name__))
    if pyperplan:
        r = solve_pyperplan(problem, time_limit_s=cap)
        rows.append(row("pyperplan", r.seconds if r.plan else None,
                        r.seconds if r.plan else None, r.plan, r.status + " (no costs)"))
    return rows


@dataclass(frozen=True, slots=True)
class BlockedRow:
    objects: int
    seed: int
    planner: str
    lower_bound: int          # the blockers' lower bound on the actions
    first_s: float | None
    proven_s: float | None
    actions: int | None
    travel_mm: int | None
    proven: bool
    bound: str                # the cost no plan beats, as far as the search got
    valid: bool               # check_placed_plan passed
    executed: bool            # the simulator ran it and holds the target at the end
    status: str
    cpu_s: float = 0.0        # the planner's CPU time (time.process_time), whole call


def blocked_main(args: argparse.Namespace) -> int:
    """Crowded tables where the greedy baseline blocks itself: A* and clingo."""
    from pipeline.planning import (
        PlacementGoal,
        PlacementPlanner,
        PlacementProblem,
        PlanningError,
        PortfolioPlacementPlanner,
        SearchPlacementPlanner,
        find_placed_violation,
    )
    from sim.errors import SimError
    from sim.execute_placed import execute_placed_plan
    from tests.pipeline.planning.tables import crowded_table, greedy_blocked, sim_scene

    sizes = args.sizes if args.sizes != list(SIZES) else [20, 30, 40]
    out: list[BlockedRow] = []
    if not args.json:
        print(f"{'objects':>7} {'seed':>4} {'planner':<9} {'lb':>3} {'first s':>8} "
              f"{'optimal s':>9} {'cpu s':>6} {'actions':>7} {'travel mm':>9} {'proven':>6}  "
              f"{'bound':<12} valid executed  status", flush=True)
    planners = {"astar": SearchPlacementPlanner, "clingo": PlacementPlanner,
                "portfolio": PortfolioPlacementPlanner}
    for n in sorted(sizes):
        for seed in greedy_blocked(n, args.per_size, args.seed):
            scene = crowded_table(n, seed)
            problem = PlacementProblem.build(scene.kb, scene.workspace,
                                             PlacementGoal.of(scene.target))
            for name in args.blocked_planners:
                planner = planners[name](scene.workspace, PlannerConfig(time_limit_s=args.cap))
                cpu0 = time.process_time()
                try:
                    p = planner.solve(problem)
                except PlanningError as err:
                    out.append(BlockedRow(n, seed, name, problem.lower_bound(), None, None,
                                          None, None, False, "-", False, False,
                                          type(err).__name__, time.process_time() - cpu0))
                else:
                    cpu = time.process_time() - cpu0
                    assert p.stats is not None
                    valid = find_placed_violation(scene.kb, scene.workspace, p) is None
                    try:
                        run = execute_placed_plan(sim_scene(scene), p.poses)
                        executed = (run.final.held is not None
                                    and run.final.held.id == scene.target)
                    except SimError:
                        executed = False
                    b = p.stats.bound
                    proven = p.stats.proven_optimal
                    out.append(BlockedRow(
                        n, seed, name, problem.lower_bound(), p.stats.first_plan_s,
                        p.stats.optimal_s, p.cost.actions, p.cost.travel_mm, proven,
                        "-" if b is None else f"{b.actions}/{b.travel_mm}", valid, executed,
                        "optimal" if proven else f"time limit {args.cap:g} s: not proven",
                        cpu))
                if not args.json:
                    r = out[-1]
                    print(f"{r.objects:>7} {r.seed:>4} {r.planner:<9} {r.lower_bound:>3} "
                          f"{_s(r.first_s):>8} {_s(r.proven_s):>9} {r.cpu_s:>6.2f} "
                          f"{_v(r.actions):>7} "
                          f"{_v(r.travel_mm):>9} {'yes' if r.proven else 'no':>6}  "
                          f"{r.bound:<12} {'yes' if r.valid else 'no':>5} "
                          f"{'yes' if r.executed else 'no':>8}  {r.status}", flush=True)
            rows = [r for r in out if r.objects == n and r.seed == seed and r.proven]
            if len({(r.actions, r.travel_mm) for r in rows}) > 1:
                print(f"MISMATCH crowded {n} seed {seed}: "
                      + ", ".join(f"{r.planner} {r.actions}/{r.travel_mm}" for r in rows),
                      file=sys.stderr)
                return 1
    if args.json:
        print(json.dumps([{k: getattr(r, k) for k in BlockedRow.__slots__} for r in out],
                         indent=2))
    return 0


def placement_main(args: argparse.Namespace) -> int:
    from tests.pipeline.planning.tables import crowded_table, greedy_trap, growing_table

    sizes = args.sizes if args.sizes != list(SIZES) else [5, 10, 20, 30, 40]
    scenes = [greedy_trap()]
    for n in sorted(sizes):
        scenes += [growing_table(n, args.seed), crowded_table(n, args.seed)]
    out: list[PlacementRow] = []
    if not args.json:
        print(f"{'family':<12} {'objects':>7} {'planner':<9} {'first s':>8} {'optimal s':>9} "
              f"{'actions':>7} {'travel mm':>9}  status", flush=True)
    for scene in scenes:
        rows = _placement_rows(scene, args.cap, args.pyperplan)
        out += rows
        if not args.json:
            for r in rows:
                print(f"{r.family:<12} {r.objects:>7} {r.planner:<9} {_s(r.first_s):>8} "
                      f"{_s(r.proven_s):>9} {_v(r.actions):>7} {_v(r.travel_mm):>9}  "
                      f"{r.status}", flush=True)
        by = {r.planner: r for r in rows}
        a, f = by["clingo"], by["fd-opt"]
        if a.proven_s is not None and f.proven_s is not None and (
                (a.actions, a.travel_mm) != (f.actions, f.travel_mm)):
            print(f"MISMATCH {scene.family}: clingo {a.actions}/{a.travel_mm}, "
                  f"Fast Downward {f.actions}/{f.travel_mm}", file=sys.stderr)
            return 1
    if args.json:
        print(json.dumps([{k: getattr(r, k) for k in PlacementRow.__slots__} for r in out],
                         indent=2))
    return 0


def _s(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f}"


def _v(v: int | None) -> str:
    return "-" if v is None else str(v)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--families", nargs="+", default=["random", "wide"],
                        choices=["random", "wide"])
    parser.add_argument("--goal", choices=[g.value for g in Goal], default=Goal.HOLD.value)
    parser.add_argument("--cap", type=float, default=10.0,
                        help="seconds before a pyperplan run is stopped (default 10)")
    parser.add_argument("--no-skip", action="store_true",
                        help="run pyperplan on larger scenes of a family even after it hit "
                             "the cap on a smaller one (by default those count as over the cap)")
    parser.add_argument("--heuristic", default="lmcut",
                        choices=["lmcut", "hmax", "blind", "bfs"],
                        help="pyperplan's optimal search: A* with this admissible heuristic, "
                             "or breadth-first search (bfs)")
    parser.add_argument("--repeat", type=int, default=3, help="ASP runs per scene (best)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random scenes")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument("--no-symmetry", action="store_true",
                        help="ASP without symmetry breaking (PlannerConfig(break_symmetry=False))")
    parser.add_argument("--placement", action="store_true",
                        help="placement mode: clingo, Fast Downward and greedy on growing and "
                             "crowded tables (sizes default 5 10 20 30 40; --cap per planner)")
    parser.add_argument("--pyperplan", action="store_true",
                        help="placement mode: also pyperplan (fewest actions, no costs)")
    parser.add_argument("--blocked", action="store_true",
                        help="placement mode on crowded tables where the greedy baseline "
                             "blocks itself (sizes default 20 30 40): A* and clingo, each "
                             "stopped after --cap seconds, validated and run in the simulator")
    parser.add_argument("--per-size", type=int, default=2,
                        help="--blocked: scenes per size, the first seeds from --seed on "
                             "where greedy blocks itself (default 2)")
    parser.add_argument("--blocked-planners", nargs="+",
                        default=["astar", "clingo", "portfolio"],
                        choices=["astar", "clingo", "portfolio"],
                        help="--blocked: the planners (default astar clingo portfolio)")
    args = parser.parse_args(argv)
    if args.blocked:
        return blocked_main(args)
    if args.placement:
        return placement_main(args)
    goal = Goal(args.goal)
    config = PlannerConfig(break_symmetry=not args.no_symmetry)

    AspPlanner().plan(wide_scene(3).kb, 1)  # warm-up: import clingo, load the program
    rows: list[Row] = []
    capped: set[str] = set()
    if not args.json:
        print(_header(args.heuristic), flush=True)
    with tempfile.TemporaryDirectory(prefix="kejia-bench-") as tmp:
        for n in sorted(args.sizes):
            for family in args.families:
                scene = wide_scene(n) if family == "wide" else random_scene(args.seed + n, n)
                blockers = len(BlockingGraph.from_kb(scene.kb).relevant(scene.target)) - 1
                asp_ms, solve_ms, length, atoms = run_asp(scene, goal, args.repeat, config)
                pp_ms: float | None = None
                pp_len: int | None = None
                skipped = family in capped and not args.no_skip
                if not skipped:
                    pp_ms, pp_len = run_pyperplan(scene, goal, args.heuristic, args.cap,
                                                  Path(tmp))
                    if pp_ms is None:
                        capped.add(family)
                if pp_len is not None and pp_len != length:
                    print(f"MISMATCH {family} n={n}: asp {length} steps, pyperplan {pp_len}",
                          file=sys.stderr)
                    return 1
                row = Row(family, n, blockers, length, asp_ms, solve_ms, atoms, pp_ms, pp_len)
                rows.append(row)
                if not args.json:
                    note = "  (not run: over the cap on a smaller scene)" if skipped else ""
                    print(_format(row, args.cap) + note, flush=True)
    if args.json:
        print(json.dumps([{**{k: getattr(r, k) for k in Row.__slots__}, "speedup": r.speedup}
                          for r in rows], indent=2))
    return 0


def _header(heuristic: str) -> str:
    search = "BFS" if heuristic == "bfs" else f"A*+{heuristic}"
    return (f"{'family':<7} {'objects':>7} {'blockers':>8} {'steps':>5} {'asp ms':>9} "
            f"{'(solve)':>8} {'atoms':>7} {'pyperplan ms':>13} {'speedup':>8}   "
            f"(pyperplan: {search})")


def _format(r: Row, cap: float) -> str:
    pp = f">{cap * 1e3:.0f}" if r.pyperplan_ms is None else f"{r.pyperplan_ms:.1f}"
    sp = f">{cap * 1e3 / r.asp_ms:.0f}x" if r.speedup is None else f"{r.speedup:.1f}x"
    return (f"{r.family:<7} {r.objects:>7} {r.blockers:>8} {r.optimum:>5} {r.asp_ms:>9.1f} "
            f"{r.solve_ms:>8.1f} {r.atoms:>7} {pp:>13} {sp:>8}")


if __name__ == "__main__":
    raise SystemExit(main())
