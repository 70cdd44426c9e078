"""The plan validator: applies a plan to the KB in plain Python, independent of ASP.

:func:`find_violation` returns the first problem (a step whose precondition fails, or a
plan that ends without reaching its goal) or ``None``; :func:`check_plan` raises
:class:`InvalidPlanError` with the same message. The semantics are those of
:mod:`.model`, written without clingo, so a bug in the ASP encoding cannot hide here.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.kb import KnowledgeBase
from pipeline.planning.errors import InvalidPlanError
from pipeline.planning.model import State
from pipeline.planning.plan import Goal, Plan, PlanStep

__all__ = ["Violation", "apply_plan", "check_plan", "find_violation"]


@dataclass(frozen=True, slots=True)
class Violation:
    """What is wrong with a plan.

    ``index`` is the position of the offending step (``len(plan)`` when the goal is not
    reached at the end); ``step`` is that step or ``None``; ``precondition`` names the
    failed condition (``hand-empty``, ``nothing-on-top``, ``nothing-in-front``,
    ``on-table``, ``holding``, ``is-target``, ``exists``, or ``goal``).
    """

    index: int
    step: PlanStep | None
    precondition: str
    reason: str

    def __str__(self) -> str:
        where = f"step {self.index} {self.step}" if self.step is not None else "the end"
        return f"{where}: {self.precondition} violated: {self.reason}"


def apply_plan(kb: KnowledgeBase, plan: Plan) -> tuple[State, ...]:
    """Apply ``plan``'s steps to the KB's initial state: the states before each step and
    after the last (``len(plan) + 1`` of them).

    Raises :class:`InvalidPlanError` at the first violated precondition.
    """
    state = State.initial(kb)
    states = [state]
    for i, s in enumerate(plan.steps):
        bad = state.violation(s.action, s.object_id, plan.target)
        if bad is not None:
            raise InvalidPlanError(str(Violation(i, s, *bad)))
        state = state.apply(s.action, s.object_id)
        states.append(state)
    return tuple(states)


def find_violation(kb: KnowledgeBase, plan: Plan) -> Violation | None:
    """The first violated precondition, or the unreached goal, or ``None`` if valid."""
    if plan.target not in kb.ids:
        return Violation(0, None, "exists", f"the target {plan.target} is not in the scene")
    state = State.initial(kb)
    for i, s in enumerate(plan.steps):
        bad = state.violation(s.action, s.object_id, plan.target)
        if bad is not None:
            return Violation(i, s, *bad)
        state = state.apply(s.action, s.object_id)
    if not state.reached(plan.goal, plan.target):
        why = (f"the robot does not hold the target {plan.target} at the end"
               if plan.goal is Goal.HOLD else
               f"the target {plan.target} is not handed over by the end")
        return Violation(len(plan), None, "goal", why)
    return None


def check_plan(kb: KnowledgeBase, plan: Plan) -> None:
    """Raise :class:`InvalidPlanError` unless ``plan`` is valid and reaches its goal."""
    bad = find_violation(kb, plan)
    if bad is not None:
        raise InvalidPlanError(f"invalid plan for {plan.target} ({plan}): {bad}")
