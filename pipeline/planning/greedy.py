"""The domain-specific baseline: topological order with greedy placement.

Fetching a target as soon as it is free, :class:`GreedyPlacementPlanner` repeatedly
takes the lowest-id object that can be grasped now among the target's current transitive blockers (a
topological order of the blocking graph), and puts it at the free location with the
least arm travel that blocks none of the objects still needed (the remaining targets and
their blockers), clearing the first target still blocked. With ``restore``, the
moved objects then go back to their places in reverse order. It never searches: when no
free location keeps the needed objects clear (it has *blocked itself*) or a moved
object cannot go back, it raises :class:`GreedyFailure` with the reason. Every plan it
returns satisfies the same rules as the ASP planner's (:mod:`.placement_model`).
"""

from __future__ import annotations

from pipeline.planning.budget import Deadline
from pipeline.planning.errors import PlacementError, PlanningTimeoutError
from pipeline.planning.placed import Move, PlacedPlan, PlacementStats, placed_plan
from pipeline.planning.placement import PlacementProblem
from pipeline.planning.placement_model import (
    PlacementPlannerBase,
    free_destinations,
    grasp_violation,
    put_violation,
)
from pipeline.planning.plan import SolverStats

__all__ = ["GreedyFailure", "GreedyPlacementPlanner"]


class GreedyFailure(PlacementError):
    """The greedy baseline found no plan (it does not search; a plan may still exist)."""


class GreedyPlacementPlanner(PlacementPlannerBase):
    """Topological order with greedy placement (see the module doc)."""

    name = "greedy"

    def solve(self, problem: PlacementProblem, deadline: Deadline | None = None) -> PlacedPlan:
        deadline = deadline or Deadline.start(self.config.time_limit_s)
        at = {x: f"home({x})" for x in problem.objects}
        moves: list[Move] = []
        moved: list[int] = []
        remaining = list(problem.goal.targets)
        limit = 4 * len(problem.objects) + len(remaining)
        while remaining:
            if deadline.expired():
                raise PlanningTimeoutError(remaining[0], self.config.time_limit_s or 0.0,
                                           len(moves), "greedy placement")
            if len(moves) > limit:
                raise GreedyFailure(f"greedy baseline: no progress after {len(moves)} moves")
            ready = [t for t in remaining if grasp_violation(problem, at, t) is None]
            if ready:
                moves.append(("fetch", ready[0], None))
                del at[ready[0]]
                remaining.remove(ready[0])
                continue
            t = remaining[0]
            needed = _needed(problem, at, remaining)
            free = [x for x in sorted(_needed(problem, at, [t]) - set(remaining))
                    if grasp_violation(problem, at, x) is None]
            if not free:
                raise GreedyFailure(f"greedy baseline: nothing blocking {t} can be grasped "
                                    f"({grasp_violation(problem, at, t)})")
            x = free[0]
            clear = needed - {x}
            dests = [d for d in free_destinations(problem, at, x)
                     if not any(d in _blockers_of(problem, at[y]) for y in clear)]
            if not dests:
                raise GreedyFailure(
                    f"greedy baseline blocked itself: {x} must move to free {t}, and no free "
                    f"place within reach keeps {sorted(clear)} clear")
            d = min(dests, key=lambda k: (problem.locations[k].travel_mm, k))
            moves.append(("move", x, d))
            at[x] = d
            moved.append(x)
        returning = set(problem.returning)
        for x in reversed(moved):
            if x not in returning:
                continue
            home = f"home({x})"
            if at.get(x) == home:
                continue
            why = grasp_violation(problem, at, x) or put_violation(
                problem, {y: v for y, v in at.items() if y != x}, x, home, at[x])
            if why is not None:
                raise GreedyFailure(f"greedy baseline cannot put {x} back: {why}")
            moves.append(("move", x, home))
            at[x] = home
        plen = sum(2 if m[0] == "move" or problem.goal.goal.value == "give" else 1
                   for m in moves)
        stats = SolverStats(planner=self.name, horizon=plen,
                            lower_bound=problem.lower_bound(),
                            movable=len(problem.objects), solver_calls=0)
        return placed_plan(problem, moves, PlacementStats(stats, proven_optimal=False))


def _blockers_of(problem: PlacementProblem, loc: str) -> tuple[str, ...]:
    return problem.blocked_by.get(loc, ())


def _needed(problem: PlacementProblem, at: dict[int, str], targets: list[int]) -> set[int]:
    """The targets and, transitively, the objects now blocking them."""
    by_loc = {loc: y for y, loc in at.items()}
    seen = set(targets)
    todo = list(targets)
    while todo:
        x = todo.pop()
        for loc in _blockers_of(problem, at[x]):
            y = by_loc.get(loc)
            if y is not None and y not in seen:
                seen.add(y)
                todo.append(y)
    return seen
