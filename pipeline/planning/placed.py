"""Placement mode's plans: steps that say where every object goes, and their cost.

A :class:`PlacedPlan` prints like the paper's plans with the destination added,
``grasp(6,0), putdown(6,cell(0,5),1), ...``; each :class:`PlacedStep` carries the
location's name, the pose of the object's box centre (metres, ``base_link``) and what it
stands on. Its cost is :class:`PlanCost`: the number of actions first, then the arm's
travel (millimetres, ``docs/planning.md``). The planners work on *moves* (a grasp and a
put-down of one object, or the grasp of a target and its hand-over): :func:`placed_plan`
expands them into steps with their poses. JSON form: ``kejia.placed_plan/1``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from pipeline.planning.errors import PlacementError
from pipeline.planning.placement import LocationKind, PlacementProblem
from pipeline.planning.plan import Action, Goal, Plan, SolverStats

__all__ = [
    "PLACED_PLAN_FORMAT",
    "Move",
    "PlacedPlan",
    "PlacedStep",
    "PlacementStats",
    "PlanCost",
    "placed_plan",
    "replay_moves",
]

PLACED_PLAN_FORMAT = "kejia.placed_plan/1"
Vec3 = tuple[float, float, float]

# A move: ("move", object, destination location) or ("fetch", target, None).
Move = tuple[str, int, str | None]


@dataclass(frozen=True, slots=True, order=True)
class PlanCost:
    """Lexicographic: fewer ``actions`` first, then less ``travel_mm``."""

    actions: int
    travel_mm: int

    def __str__(self) -> str:
        return f"{self.actions} actions, arm travel {self.travel_mm} mm"


@dataclass(frozen=True, slots=True)
class PlacedStep:
    """``action(object, step)`` (``putdown(object, location, step)``), where it happens:
    ``location`` (``None`` for a hand-over), ``pose`` the box centre there, ``support``
    the object it stands on (``None``: the table)."""

    action: Action
    object_id: int
    step: int
    location: str | None
    pose: Vec3 | None
    support: int | None = None
    travel_mm: int = 0

    def __str__(self) -> str:
        if self.action is Action.PUTDOWN:
            return f"putdown({self.object_id},{self.location},{self.step})"
        return f"{self.action.value}({self.object_id},{self.step})"


@dataclass(frozen=True, slots=True)
class PlacementStats:
    """How the plan was found: the solver's counts, whether its cost is proven optimal,
    and (diagnostics, never compared) the times to the first plan and to the proof."""

    solver: SolverStats
    proven_optimal: bool
    first_plan_s: float = field(default=0.0, compare=False)
    optimal_s: float | None = field(default=None, compare=False)
    # the cost no plan beats, as far as the search got (the plan's own cost when proven;
    # below it when a time limit ended the proof, so it depends on the machine)
    bound: PlanCost | None = field(default=None, compare=False)

    def summary(self, *, timings: bool = False) -> str:
        line = self.solver.summary(timings=timings)
        line += ", optimal" if self.proven_optimal else ", optimality not proven"
        if timings:
            line += f", first plan {self.first_plan_s * 1e3:.1f} ms"
            if self.optimal_s is not None:
                line += f", proven {self.optimal_s * 1e3:.1f} ms"
        return line


@dataclass(frozen=True, slots=True)
class PlacedPlan:
    """Steps ``0..n-1`` achieving ``goal`` for ``targets`` (``restore``: every other
    object back at its place); equality ignores the statistics."""

    steps: tuple[PlacedStep, ...]
    targets: tuple[int, ...]
    goal: Goal
    restore: bool
    moves: tuple[Move, ...] = ()
    stats: PlacementStats | None = field(default=None, compare=False)

    def __len__(self) -> int:
        return len(self.steps)

    def __str__(self) -> str:
        return ", ".join(map(str, self.steps))

    @property
    def cost(self) -> PlanCost:
        return PlanCost(len(self.steps), sum(s.travel_mm for s in self.steps))

    @property
    def actions(self) -> tuple[tuple[str, int], ...]:
        """Plain ``(action, object_id)`` pairs (the paper-mode form)."""
        return tuple((s.action.value, s.object_id) for s in self.steps)

    @property
    def poses(self) -> tuple[tuple[str, int, Vec3 | None, int | None], ...]:
        """Plain ``(action, object_id, pose, support)`` tuples (what the simulator's
        ``sim.execute_placed.execute_placed_plan`` executes)."""
        return tuple((s.action.value, s.object_id, s.pose, s.support) for s in self.steps)

    def as_plan(self) -> Plan:
        """The steps without places, as a paper-mode :class:`Plan` (one target only)."""
        if len(self.targets) != 1:
            raise PlacementError(f"a paper-mode plan has one target, not {list(self.targets)}")
        return Plan.of(self.actions, self.targets[0], self.goal,
                       None if self.stats is None else self.stats.solver)

    def to_json_dict(self, *, timings: bool = False) -> dict[str, Any]:
        """The ``kejia.placed_plan/1`` form (no times unless ``timings``)."""
        out: dict[str, Any] = {
            "format": PLACED_PLAN_FORMAT, "targets": list(self.targets),
            "goal": self.goal.value, "restore": self.restore, "plan": str(self),
            "cost": {"actions": self.cost.actions, "travel_mm": self.cost.travel_mm},
            "steps": [{"action": s.action.value, "object": s.object_id, "step": s.step,
                       "location": s.location,
                       "pose": None if s.pose is None else [round(v, 6) for v in s.pose],
                       "support": s.support, "travel_mm": s.travel_mm}
                      for s in self.steps],
        }
        if self.stats is not None:
            out["stats"] = {**self.stats.solver.to_json_dict(),
                            "proven_optimal": self.stats.proven_optimal}
            if timings:
                out["timings"] = {**self.stats.solver.timings_json_dict(),
                                  "first_plan_s": self.stats.first_plan_s,
                                  "optimal_s": self.stats.optimal_s}
        return out


def replay_moves(problem: PlacementProblem, moves: Iterable[Move]) -> list[dict[int, str]]:
    """Where every object on the table is before each move and after the last (the
    location model; no precondition is checked here: see :mod:`.placement_model`)."""
    at = {x: f"home({x})" for x in problem.objects}
    out = [dict(at)]
    for kind, x, dest in moves:
        del at[x]
        if kind == "move":
            assert dest is not None
            at[x] = dest
        out.append(dict(at))
    return out


def pose_at(problem: PlacementProblem, x: int, key: str) -> tuple[Vec3, int | None]:
    """The box centre of ``x`` at location ``key``, and what it stands on there."""
    o = problem.kb.object(x)
    assert o.position is not None and o.size is not None
    lc = problem.locations[key]
    h = o.size[2]
    if lc.kind is LocationKind.HOME:
        return o.position, problem.support.get(key)
    if lc.kind is LocationKind.CELL:
        return (lc.centre[0], lc.centre[1], problem.table_z + h / 2), None
    assert lc.owner is not None
    base = problem.kb.object(lc.owner)
    assert base.position is not None and base.size is not None
    return (lc.centre[0], lc.centre[1], base.position[2] + base.size[2] / 2 + h / 2), lc.owner


def placed_plan(problem: PlacementProblem, moves: Sequence[Move],
                stats: PlacementStats | None = None) -> PlacedPlan:
    """The steps of ``moves`` with their places and poses."""
    states = replay_moves(problem, moves)
    steps: list[PlacedStep] = []
    for (kind, x, dest), at in zip(moves, states, strict=False):
        src = at[x]
        pose, sup = pose_at(problem, x, src)
        steps.append(PlacedStep(Action.GRASP, x, len(steps), src, pose, sup,
                                problem.locations[src].travel_mm))
        if kind == "move":
            assert dest is not None
            pose, sup = pose_at(problem, x, dest)
            steps.append(PlacedStep(Action.PUTDOWN, x, len(steps), dest, pose, sup,
                                    problem.locations[dest].travel_mm))
        elif problem.goal.goal is Goal.GIVE:
            steps.append(PlacedStep(Action.GIVE, x, len(steps), None, None))
    g = problem.goal
    return PlacedPlan(tuple(steps), g.targets, g.goal, g.restore, tuple(moves), stats)
