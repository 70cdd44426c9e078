"""Manipulation planning (the paper's Sect. 4): shortest grasp sequences that free a target.

The action theory is in ASP (``theory.lp``, ``goal.lp``, ``search.lp``) and solved
incrementally with clingo (:class:`AspPlanner`); :func:`check_plan` applies any plan in
plain Python and reports the first violated precondition; :class:`BfsPlanner` is an
exhaustive reference for small scenes. Planners are picked by name from the registry
(:func:`make_planner`) with one :class:`PlannerConfig`, whose limits (time, memory,
horizon) every planner honours. :func:`resolve_target` turns an id or a sentence into the
object to plan for. See ``docs/planning.md``.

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
    PlanningError,
    PlanningTimeoutError,
    SearchLimitError,
    TargetResolutionError,
    UnknownTargetError,
)
from pipeline.planning.model import State
from pipeline.planning.plan import PLAN_FORMAT, Action, Goal, Plan, PlanStep, SolverStats
from pipeline.planning.planners import PLANNERS, Planner, make_planner, plan, register_planner
from pipeline.planning.target import TargetResolution, resolve_target
from pipeline.planning.validate import Violation, apply_plan, check_plan, find_violation

__all__ = [
    "DEFAULT_MEMORY_LIMIT_MB",
    "MAX_HORIZON",
    "MAX_MEMORY_LIMIT_MB",
    "MAX_TIME_LIMIT_S",
    "PLANNERS",
    "PLAN_FORMAT",
    "Action",
    "AspPlanner",
    "BfsPlanner",
    "BlockingCycleError",
    "BlockingGraph",
    "Goal",
    "GoalUnreachableError",
    "HorizonLimitError",
    "InvalidPlanError",
    "MemoryLimitError",
    "Plan",
    "PlanStep",
    "Planner",
    "PlannerConfig",
    "PlanningError",
    "PlanningTimeoutError",
    "SearchLimitError",
    "SolverStats",
    "State",
    "TargetResolution",
    "TargetResolutionError",
    "UnknownTargetError",
    "Violation",
    "apply_plan",
    "check_memory_limit",
    "check_plan",
    "check_time_limit",
    "find_violation",
    "make_planner",
    "plan",
    "register_planner",
    "resolve_target",
]
