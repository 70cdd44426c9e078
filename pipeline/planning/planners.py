"""The planner Protocol and registry: ``asp`` (clingo, the default) and ``bfs`` (reference).

>>> from pipeline.planning import plan
>>> plan(kb, 3)                      # doctest: +SKIP
Plan(grasp(6,0), putdown(6,1), ...)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

from pipeline.kb import KnowledgeBase
from pipeline.planning.asp import AspPlanner
from pipeline.planning.bfs import BfsPlanner
from pipeline.planning.errors import PlanningError
from pipeline.planning.plan import Goal, Plan

__all__ = ["PLANNERS", "Planner", "make_planner", "plan", "register_planner"]


@runtime_checkable
class Planner(Protocol):
    """Computes a shortest plan that achieves ``goal`` for ``target`` in ``kb``.

    Raises a :class:`~pipeline.planning.errors.PlanningError` subclass when there is none.
    """

    name: str

    def plan(self, kb: KnowledgeBase, target: int, goal: Goal = Goal.HOLD) -> Plan: ...


PlannerFactory = Callable[..., Planner]

PLANNERS: dict[str, PlannerFactory] = {"asp": AspPlanner, "bfs": BfsPlanner}


def register_planner(name: str, factory: PlannerFactory) -> None:
    """Make ``factory`` available as ``make_planner(name, ...)``."""
    PLANNERS[name] = factory


def make_planner(name: str = "asp", /, **options: Any) -> Planner:
    """The registered planner ``name`` built with its keyword options."""
    try:
        factory = PLANNERS[name]
    except KeyError as err:
        raise PlanningError(
            f"unknown planner {name!r} (registered: {', '.join(sorted(PLANNERS))})") from err
    return factory(**options)


def plan(kb: KnowledgeBase, target: int, goal: Goal | str = Goal.HOLD,
         planner: Planner | None = None) -> Plan:
    """A shortest plan for ``target`` (default planner: :class:`AspPlanner`)."""
    return (planner or AspPlanner()).plan(kb, target, Goal(goal))
