"""The clingo driver of placement mode: fewest actions, then the shortest arm travel.

``placement.lp`` is solved incrementally like the paper's mode (:mod:`.asp`): ground
``base``, then one ``step(k)`` (one *move*: a grasp and a put-down, or a target's
fetch) and ``check(k)`` per horizon, from the lower bound on; the first satisfiable
horizon has the fewest actions. At that horizon clingo's branch-and-bound optimisation
minimises the arm's travel; the last model is optimal when clingo proves it
(``PlacementStats.proven_optimal``). The time limit bounds the whole call; when it ends
after a plan was found but before the proof, the best plan so far is returned with
``proven_optimal=False`` (it is valid: every model satisfies the theory); before any
plan, :class:`PlanningTimeoutError`.

Facts go in as symbols through the backend, never as program text.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from functools import partial
from importlib import resources
from typing import Any

from pipeline.planning.budget import BYTES_PER_UNIT, Deadline, chunked, ground_bounded
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import HorizonLimitError, MemoryLimitError, PlanningTimeoutError
from pipeline.planning.placed import Move, PlacedPlan, PlacementStats, placed_plan
from pipeline.planning.placement import (
    Location,
    LocationKind,
    PlacementProblem,
)
from pipeline.planning.placement_model import PlacementPlannerBase
from pipeline.planning.plan import Goal, SolverStats

__all__ = ["PlacementPlanner", "move_bounds"]


def move_bounds(problem: PlacementProblem, config: PlannerConfig) -> tuple[int, int]:
    """The first and the last horizon tried, in moves. The first is the lower bound
    (:meth:`PlacementProblem.lower_bound`); the last is ``config.max_horizon`` actions
    when given, else every object moved twice and each target fetched."""
    g = problem.goal
    hold = 1 if g.goal is Goal.HOLD else 0
    first = (problem.lower_bound() + hold) // 2
    if config.max_horizon is not None:
        last = (config.max_horizon + hold) // 2
    else:
        last = 2 * len(problem.objects) + len(g.targets)
    return first, last


class PlacementPlanner(PlacementPlannerBase):
    """Placement plans from clingo (see the module doc): the fewest actions and, among
    those, the shortest arm travel. :meth:`plan` raises, beyond the base's errors,
    :class:`HorizonLimitError`, :class:`PlanningTimeoutError`, :class:`MemoryLimitError`."""

    name = "asp-placement"

    def solve(self, problem: PlacementProblem, deadline: Deadline | None = None,
              min_actions: int | None = None) -> PlacedPlan:
        """Solve ``problem``. With ``config.prune`` (the default) only the targets and
        their initial transitive blockers move first; a plan of the lower bound's length
        then is optimal among all plans (any such plan moves exactly those objects);
        otherwise the search is repeated with every object movable, from that length on.
        ``min_actions``: a proven lower bound on the actions of any plan (the A*
        planner's), so that the horizons below it are not tried."""
        deadline = deadline or Deadline.start(self.config.time_limit_s)
        began = time.perf_counter()  # diagnostics only
        if not self.config.prune:
            return self._solve(problem, deadline, False, None, began, min_actions)
        try:
            p = self._solve(problem, deadline, True, None, began, min_actions)
        except HorizonLimitError:
            p = None
        if p is not None and len(p) == problem.lower_bound():
            return p
        return self._solve(problem, deadline, False, p, began, min_actions)

    def _solve(self, problem: PlacementProblem, deadline: Deadline, prune: bool,
               known: PlacedPlan | None, began: float,
               min_actions: int | None = None) -> PlacedPlan:
        import clingo

        cfg = self.config
        target = problem.goal.targets[0]
        first, last = move_bounds(problem, cfg)
        if min_actions is not None:
            first = max(first, (min_actions + (1 if problem.goal.goal is Goal.HOLD else 0))
                        // 2)
        if known is not None:  # a plan with every object movable is no longer than it
            last = min(last, len(known.moves))
        if first > last:
            raise HorizonLimitError(target, cfg.max_horizon or 0, problem.lower_bound())
        units = _step_units(problem)
        hint = _greedy_hint(problem, cfg) if cfg.search_control else None
        ctl = clingo.Control(["--opt-mode=opt", "--stats", f"--parallel-mode={cfg.threads}",
                              "--heuristic=Domain" if hint else "--heuristic=Berkmin"],
                             logger=lambda _c, _m: None, message_limit=100)
        with resources.as_file(resources.files("pipeline.planning") / "placement.lp") as lp:
            ctl.load(str(lp))
        movable = movable_objects(problem, prune)
        _add_facts(ctl, problem, movable)
        ctl.ground([("base", [])])
        grounded = 0
        calls = 0
        found: list[tuple[list[Any], float, tuple[int, ...]]] = []
        proven = False
        proof_s = 0.0
        horizon = first
        for horizon in range(first, last + 1):
            self._check_memory(target, units * horizon, horizon)
            parts = ("step", "control") if cfg.search_control else ("step",)
            steps: list[tuple[str, Sequence[Any]]] = [
                (p, [clingo.Number(k)]) for k in range(grounded + 1, horizon + 1)
                for p in parts]
            chunks = chunked(steps, [units // len(parts)] * len(steps)) if steps else [[]]
            chunks[-1].append(("check", [clingo.Number(horizon)]))
            ground_bounded(ctl.ground, chunks, deadline, partial(
                PlanningTimeoutError, target, cfg.time_limit_s or 0.0, horizon, "grounding"))
            grounded = horizon
            query = clingo.Function("query", [clingo.Number(horizon)])
            if hint is not None and len(hint) == horizon:
                _add_hint(ctl, hint)
            ctl.assign_external(query, True)
            calls += 1
            sat, proven = _solve(ctl, found, began, deadline)
            proof_s = time.perf_counter() - began
            if sat is None:  # time out
                if not found:
                    raise PlanningTimeoutError(target, cfg.time_limit_s or 0.0, horizon)
                break
            if sat:
                break
            ctl.release_external(query)
        if not found:
            raise HorizonLimitError(target, 2 * last - (1 if problem.goal.goal is Goal.HOLD
                                                        else 0), problem.lower_bound())
        first_s = found[0][1]
        symbols = found[-1][0]
        total = time.perf_counter() - began
        stats = ctl.statistics
        lp = stats["problem"]["lp"]
        solvers = stats["accu"]["solving"]["solvers"]
        moves = _decode(symbols)
        plen = sum(2 if m[0] == "move" or problem.goal.goal is Goal.GIVE else 1
                   for m in moves)
        solver = SolverStats(
            planner=self.name, horizon=plen, lower_bound=problem.lower_bound(),
            movable=len(problem.objects), solver_calls=calls,
            models=int(stats["accu"]["models"]["enumerated"]), atoms=int(lp["atoms"]),
            rules=int(lp["rules"]), choices=int(solvers["choices"]),
            conflicts=int(solvers["conflicts"]),
            solve_time_s=float(stats["accu"]["times"]["solve"]), total_time_s=total)
        return placed_plan(problem, moves, PlacementStats(
            solver, proven, first_s, proof_s if proven else None))

    def _check_memory(self, target: int, units: int, horizon: int) -> None:
        limit = self.config.memory_limit_mb
        needed = units * BYTES_PER_UNIT / 2**20
        if needed > limit:
            raise MemoryLimitError(
                target, limit, needed,
                f"the ground placement program up to {horizon} moves (about {units:,} "
                "candidate moves, fluents and blocking instances, estimated before "
                "grounding)")


def _step_units(problem: PlacementProblem) -> int:
    """Estimated ground size of one step: a move candidate and a position fluent per
    (object, location it fits), a blocking instance per blocking pair, a conflict
    check per (object, conflicting pair)."""
    fits = sum(len(v) for v in problem.fits.values())
    return 3 * fits + len(problem.blocks) + len(problem.conflicts) + len(problem.objects)


def loc_symbol(lc: Location) -> Any:
    from clingo import Function, Number

    if lc.kind is LocationKind.CELL:
        assert lc.index is not None
        return Function("cell", [Number(lc.index[0]), Number(lc.index[1])])
    assert lc.owner is not None
    return Function(lc.kind.value, [Number(lc.owner)])


def movable_objects(problem: PlacementProblem, prune: bool) -> dict[int, int]:
    """The objects the planner may move, each with its earliest step (0-based count of
    its initial transitive blockers: each is grasped before it). With ``prune`` only the
    targets and their initial transitive blockers move."""
    from pipeline.planning.blockers import BlockingGraph

    graph = BlockingGraph.from_kb(problem.kb)
    keep: set[int] = set(problem.objects)
    if prune:
        keep = set()
        for t in problem.goal.targets:
            keep |= graph.relevant(t)
    return {x: len(graph.relevant(x)) - 1 for x in sorted(keep)}


def _add_facts(ctl: Any, problem: PlacementProblem, movable: dict[int, int]) -> None:
    from clingo import Function, Number

    sym = {k: loc_symbol(lc) for k, lc in problem.locations.items()}

    def fact(name: str, *args: Any) -> None:
        backend.add_rule([backend.add_atom(Function(name, list(args)))])

    g = problem.goal
    with ctl.backend() as backend:
        for x in problem.objects:
            fact("obj", Number(x))
        for x, e in movable.items():
            fact("earliest", Number(x), Number(e))
            for key in problem.fits[x]:
                fact("fits", Number(x), sym[key])
        for t in g.targets:
            fact("target", Number(t))
        fact("goal", Function(g.goal.value))
        for x in problem.returning:
            fact("returns", Number(x))
        for key, lc in problem.locations.items():
            if lc.reachable:
                fact("reach", sym[key])
            fact("travel", sym[key], Number(lc.travel_mm))
        for a, b in sorted(problem.blocks):
            fact("blocks", sym[a], sym[b])
        for a, b in sorted(problem.conflicts):
            fact("conflict", sym[a], sym[b])
        for key, y in sorted(problem.support.items()):
            fact("support", sym[key], Number(y))


def _greedy_hint(problem: PlacementProblem, config: PlannerConfig) -> list[Move] | None:
    """The greedy baseline's moves, if it finds a plan (a search hint only: the solver
    is told to try these moves first; it still proves or improves everything)."""
    from pipeline.planning.errors import PlanningError
    from pipeline.planning.greedy import GreedyPlacementPlanner

    try:
        return list(GreedyPlacementPlanner(problem.workspace, config).solve(problem).moves)
    except PlanningError:
        return None


def _add_hint(ctl: Any, moves: list[Move]) -> None:
    """Domain heuristic: decide the greedy plan's move atoms first, true (clingo's
    ``#heuristic ... [1@1, true]`` through the backend)."""
    from clingo import Function, HeuristicType, Number

    with ctl.backend() as backend:
        for k, (kind, x, dest) in enumerate(moves, start=1):
            if kind == "move":
                assert dest is not None
                lc = _parse_loc(dest)
                sym = Function("move", [Number(x), lc, Number(k)])
            else:
                sym = Function("fetch", [Number(x), Number(k)])
            atom = ctl.symbolic_atoms[sym]
            if atom is None:
                continue
            backend.add_heuristic(atom.literal, HeuristicType.Sign, 1, 1, [])
            backend.add_heuristic(atom.literal, HeuristicType.Level, 1, 1, [])


def _parse_loc(key: str) -> Any:
    from clingo import Function, Number

    name, _, rest = key.partition("(")
    return Function(name, [Number(int(v)) for v in rest.rstrip(")").split(",")])


def _solve(ctl: Any, found: list[tuple[list[Any], float, tuple[int, ...]]], began: float,
           deadline: Deadline) -> tuple[bool | None, bool]:
    """Solve at the current horizon: (satisfiable, or None on time-out; proven optimal)."""
    def on_model(m: Any) -> None:
        found.append((m.symbols(shown=True), time.perf_counter() - began, tuple(m.cost)))

    before = len(found)
    left = deadline.remaining()
    with ctl.solve(on_model=on_model, async_=True) as handle:
        if not handle.wait(left):
            handle.cancel()
            handle.wait()
            return None, False
        result = handle.get()
    sat = bool(result.satisfiable)
    return sat, sat and len(found) > before and bool(result.exhausted)


def _decode(symbols: list[Any]) -> list[Move]:
    steps: dict[int, Move] = {}
    for s in symbols:
        if s.name == "move" and len(s.arguments) == 3:
            x, loc, k = s.arguments
            steps[k.number] = ("move", x.number, str(loc))
        elif s.name == "fetch" and len(s.arguments) == 2:
            x, k = s.arguments
            steps[k.number] = ("fetch", x.number, None)
    return [steps[k] for k in sorted(steps)]
