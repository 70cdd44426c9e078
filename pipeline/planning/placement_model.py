"""Placement mode's action theory in plain Python, on the problem's locations.

The same rules as ``placement.lp``, written without clingo (the greedy baseline plans
with them, the tests check every ASP plan against them). The geometric check of a plan,
independent of the locations, is :mod:`.placement_check`.

- grasp ``x`` (the first half of a move or a fetch): ``x`` on the table, at a location
  within reach, and no object at a location that blocks ``x``'s;
- put ``x`` down at ``L``: ``L`` is one of ``fits[x]``, not where ``x`` was, not occupied,
  no occupied location conflicts with it (other than ``x``'s own former place), and its
  support (if any) stands at its home;
- fetch ``x``: ``x`` is a target; with goal ``hold`` nothing follows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from pipeline.kb import KnowledgeBase
from pipeline.planning.budget import Deadline
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import NoFreeSpaceError
from pipeline.planning.placed import Move, PlacedPlan
from pipeline.planning.placement import PlacementGoal, PlacementProblem
from pipeline.planning.plan import Goal
from pipeline.planning.workspace import Workspace

__all__ = [
    "PlacementPlannerBase",
    "check_first_move",
    "free_destinations",
    "grasp_violation",
    "move_violation",
    "moves_violation",
    "put_violation",
]


def _blocking(problem: PlacementProblem, at: Mapping[int, str], x: int) -> list[int]:
    where = set(problem.blocked_by.get(at[x], ()))
    return sorted(y for y, loc in at.items() if y != x and loc in where)


def grasp_violation(problem: PlacementProblem, at: Mapping[int, str], x: int) -> str | None:
    """Why ``x`` cannot be grasped with the objects at ``at``, or ``None``."""
    if x not in at:
        return f"{x} is not on the table"
    loc = problem.locations[at[x]]
    if not loc.reachable:
        return f"{x} at {loc.key} is out of the arm's reach"
    blockers = _blocking(problem, at, x)
    if blockers:
        return f"{x} at {at[x]} is blocked by {', '.join(map(str, blockers))}"
    return None


def put_violation(problem: PlacementProblem, at: Mapping[int, str], x: int,
                  dest: str, src: str) -> str | None:
    """Why ``x`` (just grasped from ``src``) cannot be put down at ``dest``, or ``None``;
    ``at`` holds the objects still on the table."""
    if dest not in problem.fits.get(x, ()):
        return f"{x} does not fit at {dest} (or it is out of reach)"
    if dest == src:
        return f"{x} would be put back where it was grasped ({dest})"
    occupied = {loc: y for y, loc in at.items() if y != x}
    if dest in occupied:
        return f"{dest} is occupied by {occupied[dest]}"
    for other in problem.conflicting.get(dest, ()):
        if other in occupied:
            return f"{dest} overlaps {other}, occupied by {occupied[other]}"
    sup = problem.support.get(dest)
    if sup is not None and at.get(sup) != f"home({sup})":
        return f"{dest} needs {sup} standing at its home"
    return None


def move_violation(problem: PlacementProblem, at: Mapping[int, str], move: Move) -> str | None:
    kind, x, dest = move
    bad = grasp_violation(problem, at, x)
    if bad is not None:
        return bad
    if kind == "fetch":
        if x not in problem.goal.targets:
            return f"only a target is fetched, not {x}"
        return None
    if kind != "move" or dest is None:
        return f"unknown move {move!r}"
    rest = {y: loc for y, loc in at.items() if y != x}
    return put_violation(problem, rest, x, dest, at[x])


def moves_violation(problem: PlacementProblem, moves: Sequence[Move]) -> str | None:
    """The first broken rule of ``moves`` (or an unreached goal), or ``None``."""
    at = {x: f"home({x})" for x in problem.objects}
    fetched: list[int] = []
    g = problem.goal
    for i, m in enumerate(moves):
        if g.goal is Goal.HOLD and fetched:
            return f"move {i}: nothing may follow taking the target"
        bad = move_violation(problem, at, m)
        if bad is not None:
            return f"move {i} {m}: {bad}"
        kind, x, dest = m
        del at[x]
        if kind == "move":
            assert dest is not None
            at[x] = dest
        else:
            fetched.append(x)
    missing = sorted(set(g.targets) - set(fetched))
    if missing:
        return f"targets {missing} are not fetched"
    if g.restore:
        away = sorted(x for x in problem.returning if at.get(x) != f"home({x})")
        if away:
            return f"objects {away} are not back at their places"
    return None


def free_destinations(problem: PlacementProblem, at: Mapping[int, str], x: int) -> list[str]:
    """The locations where ``x`` (on the table at ``at[x]``) can be put down now."""
    rest = {y: loc for y, loc in at.items() if y != x}
    return [d for d in problem.fits.get(x, ())
            if put_violation(problem, rest, x, d, at[x]) is None]


def check_first_move(problem: PlacementProblem) -> None:
    """Raise :class:`NoFreeSpaceError` when no plan can even start: no target can be
    fetched at once and no graspable object has a free place to go (every plan's first
    move is one of these)."""
    at = {x: f"home({x})" for x in problem.objects}
    if any(grasp_violation(problem, at, t) is None for t in problem.goal.targets):
        return
    graspable = [x for x in problem.objects if grasp_violation(problem, at, x) is None]
    if any(free_destinations(problem, at, x) for x in graspable):
        return
    ws = problem.workspace
    t = problem.goal.targets[0]
    names = ", ".join(f"{x} ({problem.kb.object(x).name!r})" for x in graspable) or "none"
    raise NoFreeSpaceError(
        f"no plan for {t}: no free space: it is blocked ({grasp_violation(problem, at, t)}) "
        f"and none of the objects that can be grasped now ({names}) has a free place to "
        f"go: every cell of {ws.cell_m:g} m within reach that holds it is occupied"
        + (" and no object's top supports it" if ws.stacking else "")
        + "; give the table's extent, a different cell size or another robot pose")


class PlacementPlannerBase:
    """What every placement planner shares: a workspace and a configuration, and
    :meth:`plan`, which builds the problem (with its reasons for bad input), checks that
    a first move exists and calls the planner's :meth:`solve` under the configured time
    limit (started before the problem is built)."""

    name = "placement"

    def __init__(self, workspace: Workspace, config: PlannerConfig | None = None) -> None:
        self.workspace = workspace
        self.config = config or PlannerConfig()

    def plan(self, kb: KnowledgeBase, goal: PlacementGoal) -> PlacedPlan:
        """A plan for ``goal`` on ``kb``: the errors of :meth:`PlacementProblem.build` and
        :func:`check_first_move` (with their reasons), then those of :meth:`solve`."""
        deadline = Deadline.start(self.config.time_limit_s)
        problem = PlacementProblem.build(kb, self.workspace, goal)
        check_first_move(problem)
        return self.solve(problem, deadline)

    def solve(self, problem: PlacementProblem, deadline: Deadline | None = None) -> PlacedPlan:
        raise NotImplementedError
