"""The planner Protocol and registry: ``asp`` (clingo, the default) and ``bfs`` (reference).

Every registered factory takes the one :class:`~pipeline.planning.config.PlannerConfig`
(or ``None`` for the defaults), so a caller picks a planner by name and nothing else:
``make_planner("bfs", config=PlannerConfig(time_limit_s=5))``.

>>> from pipeline.planning import plan
>>> plan(kb, 3)                      # doctest: +SKIP
Plan(grasp(6,0), putdown(6,1), ...)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from pipeline.kb import KnowledgeBase
from pipeline.planning.asp import AspPlanner
from pipeline.planning.bfs import BfsPlanner
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import PlanningError
from pipeline.planning.greedy import GreedyPlacementPlanner
from pipeline.planning.placed import PlacedPlan
from pipeline.planning.placement import PlacementGoal
from pipeline.planning.placement_asp import PlacementPlanner
from pipeline.planning.placement_portfolio import PortfolioPlacementPlanner
from pipeline.planning.placement_search import SearchPlacementPlanner
from pipeline.planning.plan import Goal, Plan
from pipeline.planning.workspace import Workspace

__all__ = [
    "PLACEMENT_PLANNERS",
    "PLANNERS",
    "PlacementPlannerProtocol",
    "Planner",
    "make_placement_planner",
    "make_planner",
    "plan",
    "register_planner",
]


@runtime_checkable
class Planner(Protocol):
    """Computes a shortest plan that achieves ``goal`` for ``target`` in ``kb``.

    Raises a :class:`~pipeline.planning.errors.PlanningError` subclass when there is none.
    """

    name: str

    def plan(self, kb: KnowledgeBase, target: int, goal: Goal = Goal.HOLD) -> Plan: ...


PlannerFactory = Callable[[PlannerConfig | None], Planner]

PLANNERS: dict[str, PlannerFactory] = {"asp": AspPlanner, "bfs": BfsPlanner}


def register_planner(name: str, factory: PlannerFactory) -> None:
    """Make ``factory`` available as ``make_planner(name, ...)``."""
    PLANNERS[name] = factory


def make_planner(name: str = "asp", /, config: PlannerConfig | None = None) -> Planner:
    """The registered planner ``name`` with ``config`` (default: ``PlannerConfig()``)."""
    try:
        factory = PLANNERS[name]
    except KeyError as err:
        raise PlanningError(
            f"unknown planner {name!r} (registered: {', '.join(sorted(PLANNERS))})") from err
    return factory(config)


def plan(kb: KnowledgeBase, target: int, goal: Goal | str = Goal.HOLD,
         planner: Planner | None = None) -> Plan:
    """A shortest plan for ``target`` (default: the registry's ``asp`` with the default
    :class:`PlannerConfig`)."""
    return (planner or make_planner("asp")).plan(kb, target, Goal(goal))


@runtime_checkable
class PlacementPlannerProtocol(Protocol):
    """Plans that say where every removed object goes (placement mode)."""

    name: str

    def plan(self, kb: KnowledgeBase, goal: PlacementGoal) -> PlacedPlan: ...


PlacementFactory = Callable[[Workspace, PlannerConfig | None], PlacementPlannerProtocol]

PLACEMENT_PLANNERS: dict[str, PlacementFactory] = {
    "asp": PlacementPlanner, "astar": SearchPlacementPlanner, "greedy": GreedyPlacementPlanner,
    "portfolio": PortfolioPlacementPlanner}


def make_placement_planner(name: str, workspace: Workspace,
                           config: PlannerConfig | None = None) -> PlacementPlannerProtocol:
    """The registered placement planner ``name`` (``asp``: clingo, optimal; ``astar``:
    A* search, optimal, for crowded tables; ``portfolio``: A*, then clingo from A*'s
    bound; ``greedy``: the baseline) for ``workspace``."""
    try:
        factory = PLACEMENT_PLANNERS[name]
    except KeyError as err:
        raise PlanningError(
            f"unknown placement planner {name!r} (registered: "
            f"{', '.join(sorted(PLACEMENT_PLANNERS))})") from err
    return factory(workspace, config)
