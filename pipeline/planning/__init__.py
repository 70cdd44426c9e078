"""Manipulation planning (the paper's Sect. 4): shortest grasp sequences that free a target.

The action theory is in ASP (``theory.lp``, ``goal.lp``, ``search.lp``) and solved
incrementally with clingo (:class:`AspPlanner`); :func:`check_plan` applies any plan in
plain Python and reports the first violated precondition; :class:`BfsPlanner` is an
exhaustive reference for small scenes. Planners are picked by name from the registry
(:func:`make_planner`) with one :class:`PlannerConfig`, whose limits (time, memory,
horizon) every planner honours. :func:`resolve_target` turns an id or a sentence into the
object to plan for. Placement mode (:class:`PlacementPlanner`, :class:`Workspace`,
:class:`PlacementGoal`) says where every removed object goes, for one target, several, or
restoring the scene; :func:`check_placed_plan` checks its geometry. See
``docs/planning.md``.

>>> from pipeline.planning import plan, resolve_target
>>> target = resolve_target("the food to the left of a drink", kb).require()  # doctest: +SKIP
>>> str(plan(kb, target))                                                    # doctest: +SKIP
'grasp(6,0), putdown(6,1), grasp(7,2), putdown(7,3), grasp(2,4), putdown(2,5), grasp(3,6)'
"""

from pipeline.planning.asp import AspPlanner
from pipeline.planning.bfs import BfsPlanner
from pipeline.planning.blockers import BlockingGraph
from pipeline.planning.config import (
    DEFAULT_MEMORY_LIMIT_MB,
    MAX_HORIZON,
    MAX_MEMORY_LIMIT_MB,
    MAX_TIME_LIMIT_S,
    PlannerConfig,
    check_memory_limit,
    check_time_limit,
)
from pipeline.planning.errors import (
    BlockingCycleError,
    GoalUnreachableError,
    HorizonLimitError,
    InvalidPlanError,
    MemoryLimitError,
    NoFreeSpaceError,
    PlacementError,
    PlanningError,
    PlanningTimeoutError,
    SearchLimitError,
    TargetResolutionError,
    UnknownTargetError,
    UnreachableError,
)
from pipeline.planning.greedy import GreedyFailure, GreedyPlacementPlanner
from pipeline.planning.model import State
from pipeline.planning.pddl import PddlTask, to_pddl
from pipeline.planning.placed import (
    PLACED_PLAN_FORMAT,
    PlacedPlan,
    PlacedStep,
    PlacementStats,
    PlanCost,
)
from pipeline.planning.placement import Location, PlacementGoal, PlacementProblem
from pipeline.planning.placement_asp import PlacementPlanner
from pipeline.planning.placement_check import (
    PlacedViolation,
    check_placed_plan,
    find_placed_violation,
)
from pipeline.planning.placement_portfolio import PortfolioPlacementPlanner
from pipeline.planning.placement_search import SearchPlacementPlanner
from pipeline.planning.plan import PLAN_FORMAT, Action, Goal, Plan, PlanStep, SolverStats
from pipeline.planning.planners import (
    PLACEMENT_PLANNERS,
    PLANNERS,
    Planner,
    make_placement_planner,
    make_planner,
    plan,
    register_planner,
)
from pipeline.planning.target import TargetResolution, resolve_target
from pipeline.planning.validate import Violation, apply_plan, check_plan, find_violation
from pipeline.planning.workspace import Workspace

__all__ = [
    "DEFAULT_MEMORY_LIMIT_MB",
    "MAX_HORIZON",
    "MAX_MEMORY_LIMIT_MB",
    "MAX_TIME_LIMIT_S",
    "PLACED_PLAN_FORMAT",
    "PLACEMENT_PLANNERS",
    "PLANNERS",
    "PLAN_FORMAT",
    "Action",
    "AspPlanner",
    "BfsPlanner",
    "BlockingCycleError",
    "BlockingGraph",
    "Goal",
    "GoalUnreachableError",
    "GreedyFailure",
    "GreedyPlacementPlanner",
    "HorizonLimitError",
    "InvalidPlanError",
    "Location",
    "MemoryLimitError",
    "NoFreeSpaceError",
    "PddlTask",
    "PlacedPlan",
    "PlacedStep",
    "PlacedViolation",
    "PlacementError",
    "PlacementGoal",
    "PlacementPlanner",
    "PlacementProblem",
    "PlacementStats",
    "Plan",
    "PlanCost",
    "PlanStep",
    "Planner",
    "PlannerConfig",
    "PlanningError",
    "PlanningTimeoutError",
    "PortfolioPlacementPlanner",
    "SearchLimitError",
    "SearchPlacementPlanner",
    "SolverStats",
    "State",
    "TargetResolution",
    "TargetResolutionError",
    "UnknownTargetError",
    "UnreachableError",
    "Violation",
    "Workspace",
    "apply_plan",
    "check_memory_limit",
    "check_placed_plan",
    "check_plan",
    "check_time_limit",
    "find_placed_violation",
    "find_violation",
    "make_placement_planner",
    "make_planner",
    "plan",
    "register_planner",
    "resolve_target",
    "to_pddl",
]
