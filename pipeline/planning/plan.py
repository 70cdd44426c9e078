"""The typed plan: actions, goals, steps, solver statistics and the JSON form.

A plan prints the way the paper writes it, ``grasp(6,0), putdown(6,1), grasp(7,2)``: the
action, the object id and the time step (from 0). Its JSON form (``kejia.plan/1``) is
documented in ``docs/planning.md``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from pipeline.planning.errors import PlanningError

__all__ = [
    "PLAN_FORMAT",
    "Action",
    "Goal",
    "Plan",
    "PlanStep",
    "SolverStats",
]

PLAN_FORMAT = "kejia.plan/1"


class Action(StrEnum):
    """The robot's actions: pick an object up, set it down in free space, hand it over."""

    GRASP = "grasp"
    PUTDOWN = "putdown"
    GIVE = "give"


class Goal(StrEnum):
    """What the plan achieves for the target: the robot holds it, or the user does."""

    HOLD = "hold"
    GIVE = "give"


@dataclass(frozen=True, slots=True)
class PlanStep:
    """One action of a plan: ``action(object_id, step)``."""

    action: Action
    object_id: int
    step: int

    def __str__(self) -> str:
        return f"{self.action.value}({self.object_id},{self.step})"

    @classmethod
    def parse(cls, text: str) -> PlanStep:
        """Read ``grasp(6,0)`` back (spaces allowed)."""
        raw = text.strip()
        name, sep, rest = raw.partition("(")
        if not sep or not rest.endswith(")"):
            raise PlanningError(f"{text!r} is not a plan step (expected e.g. 'grasp(6,0)')")
        try:
            action = Action(name.strip())
            obj, step = (int(v) for v in rest[:-1].split(","))
        except ValueError as err:
            raise PlanningError(
                f"{text!r} is not a plan step (expected action(object,step) with action one "
                f"of {[a.value for a in Action]})") from err
        return cls(action, obj, step)


@dataclass(frozen=True, slots=True)
class SolverStats:
    """How the plan was found.

    Counts are deterministic for a given input and configuration; the two times (seconds,
    as measured by the solver) are diagnostics that vary from run to run, so they take no
    part in comparisons and appear in the JSON form and :meth:`summary` only on request.

    ``horizon`` is the plan length; ``lower_bound`` the horizon solving started from;
    ``movable`` the number of objects the planner was allowed to move (the target and
    its transitive blockers, or every object without pruning); ``solver_calls`` the number
    of ``solve`` calls (one per horizon tried); ``atoms``/``rules`` the size of the ground
    program; ``choices``/``conflicts`` the search effort summed over all calls.
    """

    planner: str
    horizon: int
    lower_bound: int
    movable: int
    solver_calls: int = 0
    models: int = 0
    atoms: int = 0
    rules: int = 0
    choices: int = 0
    conflicts: int = 0
    solve_time_s: float = field(default=0.0, compare=False)
    total_time_s: float = field(default=0.0, compare=False)

    @property
    def relevant(self) -> int:
        """Former name of :attr:`movable` (kept for callers not yet renamed)."""
        return self.movable

    def to_json_dict(self) -> dict[str, Any]:
        """The counts (no timings: see :meth:`timings_json_dict`)."""
        return {
            "planner": self.planner, "horizon": self.horizon, "lower_bound": self.lower_bound,
            "movable": self.movable, "solver_calls": self.solver_calls,
            "models": self.models, "atoms": self.atoms, "rules": self.rules,
            "choices": self.choices, "conflicts": self.conflicts,
        }

    def timings_json_dict(self) -> dict[str, float]:
        """The two times, seconds: ``{"solve_s": ..., "total_s": ...}``."""
        return {"solve_s": self.solve_time_s, "total_s": self.total_time_s}

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any],
                       timings: Mapping[str, Any] | None = None) -> SolverStats:
        """Read :meth:`to_json_dict`'s form back (and :meth:`timings_json_dict`'s, if given)."""
        try:
            t = timings or {}
            return cls(
                planner=str(data["planner"]), horizon=int(data["horizon"]),
                lower_bound=int(data["lower_bound"]), movable=int(data["movable"]),
                solver_calls=int(data.get("solver_calls", 0)), models=int(data.get("models", 0)),
                atoms=int(data.get("atoms", 0)), rules=int(data.get("rules", 0)),
                choices=int(data.get("choices", 0)), conflicts=int(data.get("conflicts", 0)),
                solve_time_s=float(t.get("solve_s", 0.0)),
                total_time_s=float(t.get("total_s", 0.0)))
        except (KeyError, TypeError, ValueError) as err:
            raise PlanningError(f"malformed solver statistics: {err!r}") from err

    def summary(self, *, timings: bool = False) -> str:
        """One line for people, the one formatter of solver statistics:
        ``asp: horizon 7 (lower bound 7), 4 movable objects, 1 solver call, ...``; the
        times (``solve 1.2 ms, total 9.8 ms``) only with ``timings=True``, so that the line
        is the same on every run."""
        line = (f"{self.planner}: horizon {self.horizon} (lower bound {self.lower_bound}), "
                f"{_n(self.movable, 'movable object')}, "
                f"{_n(self.solver_calls, 'solver call')}, "
                f"{_n(self.atoms, 'atom')}, {_n(self.rules, 'rule')}, "
                f"{_n(self.choices, 'choice')}, {_n(self.conflicts, 'conflict')}")
        if timings:
            line += (f", solve {self.solve_time_s * 1e3:.1f} ms, "
                     f"total {self.total_time_s * 1e3:.1f} ms")
        return line


def _n(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


@dataclass(frozen=True, slots=True)
class Plan:
    """A sequence of steps numbered ``0..n-1`` that achieves ``goal`` for ``target``.

    Two plans are equal when their steps, target and goal are; the statistics do not take
    part in comparisons (they hold timings).
    """

    steps: tuple[PlanStep, ...]
    target: int
    goal: Goal = Goal.HOLD
    stats: SolverStats | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        for i, s in enumerate(self.steps):
            if s.step != i:
                raise PlanningError(
                    f"plan steps must be numbered 0..{len(self.steps) - 1} in order; "
                    f"step {i} is {s}")

    @classmethod
    def of(cls, actions: Iterable[tuple[Action | str, int]], target: int,
           goal: Goal = Goal.HOLD, stats: SolverStats | None = None) -> Plan:
        """Build a plan from ``(action, object_id)`` pairs, numbering the steps."""
        steps = tuple(PlanStep(Action(a), int(o), i) for i, (a, o) in enumerate(actions))
        return cls(steps, target, goal, stats)

    def __len__(self) -> int:
        return len(self.steps)

    def __str__(self) -> str:
        return ", ".join(map(str, self.steps))

    @property
    def actions(self) -> tuple[tuple[str, int], ...]:
        """The steps as plain ``(action, object_id)`` pairs (what the simulator executes)."""
        return tuple((s.action.value, s.object_id) for s in self.steps)

    @property
    def moved(self) -> tuple[int, ...]:
        """Objects grasped before the target, in the order they are cleared away."""
        return tuple(s.object_id for s in self.steps
                     if s.action is Action.GRASP and s.object_id != self.target)

    # ------------------------------------------------------------------ JSON form
    def to_json_dict(self, *, timings: bool = False) -> dict[str, Any]:
        """The ``kejia.plan/1`` form. It holds no timings (the same plan gives the same
        bytes on every run) unless ``timings``, which adds a separate ``timings`` field."""
        out: dict[str, Any] = {
            "format": PLAN_FORMAT, "target": self.target, "goal": self.goal.value,
            "plan": str(self),
            "steps": [{"action": s.action.value, "object": s.object_id, "step": s.step}
                      for s in self.steps],
        }
        if self.stats is not None:
            out["stats"] = self.stats.to_json_dict()
            if timings:
                out["timings"] = self.stats.timings_json_dict()
        return out

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any]) -> Plan:
        if not isinstance(data, Mapping):
            raise PlanningError("a plan must be a JSON object")
        fmt = data.get("format", PLAN_FORMAT)
        if fmt != PLAN_FORMAT:
            raise PlanningError(f"unsupported plan format {fmt!r} (expected {PLAN_FORMAT!r})")
        try:
            steps = tuple(PlanStep(Action(s["action"]), int(s["object"]), int(s["step"]))
                          for s in data["steps"])
            target = int(data["target"])
            goal = Goal(data.get("goal", Goal.HOLD.value))
        except (KeyError, TypeError, ValueError) as err:
            raise PlanningError(f"malformed plan: {err!r}") from err
        stats = data.get("stats")
        return cls(steps, target, goal,
                   None if stats is None else SolverStats.from_json_dict(stats,
                                                                        data.get("timings")))
