"""Manipulation planning (the paper's Sect. 4): shortest grasp sequences that free a target.

The action theory is in ASP (``theory.lp``, ``goal.lp``, ``search.lp``) and solved
incrementally with clingo (:class:`AspPlanner`); :func:`check_plan` replays any plan in
plain Python and reports the first violated precondition; :class:`BfsPlanner` is an
exhaustive reference for small scenes. See ``docs/planning.md``.

>>> from pipeline.planning import plan
>>> str(plan(kb, 3))                                    # doctest: +SKIP
'grasp(6,0), putdown(6,1), grasp(7,2), putdown(7,3), grasp(2,4), putdown(2,5), grasp(3,6)'
"""

from pipeline.planning.asp import AspPlanner, PlannerConfig
from pipeline.planning.bfs import BfsPlanner
from pipeline.planning.blockers import BlockingGraph
from pipeline.planning.errors import (
    BlockingCycleError,
    GoalUnreachableError,
    HorizonLimitError,
    InvalidPlanError,
    PlanningError,
    PlanningTimeoutError,
    SearchLimitError,
    TargetResolutionError,
    UnknownTargetError,
)
from pipeline.planning.model import State
from pipeline.planning.plan import PLAN_FORMAT, Action, Goal, Plan, PlanStep, SolverStats
from pipeline.planning.planners import PLANNERS, Planner, make_planner, plan, register_planner
from pipeline.planning.validate import Violation, check_plan, find_violation, replay

__all__ = [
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
    "Plan",
    "PlanStep",
    "Planner",
    "PlannerConfig",
    "PlanningError",
    "PlanningTimeoutError",
    "SearchLimitError",
    "SolverStats",
    "State",
    "TargetResolutionError",
    "UnknownTargetError",
    "Violation",
    "check_plan",
    "find_violation",
    "make_planner",
    "plan",
    "register_planner",
    "replay",
]
