"""The A* planner, then clingo from the bound it proved: one optimal placement planner.

:class:`PortfolioPlacementPlanner` runs the A* planner (:mod:`.placement_search`) with
three quarters of ``config.time_limit_s`` (all of it without a limit: then A* alone decides;
its fewest-actions phase and order-aware bound prove most crowded tables itself). When
A* proves its plan optimal, that is the answer. Otherwise clingo
(:class:`~.placement_asp.PlacementPlanner`) gets the rest of the time, starting at the
number of actions A* has proven no plan goes below (at least the bound of its start
state, :func:`~.placement_search.action_bound`, even when A* found no plan; the horizons
under it need no
unsatisfiability proof); the cheaper of the two plans is returned, proven optimal when
clingo proved it. When clingo finds nothing in time, A*'s plan comes back unproven,
with the bound it proved (``PlacementStats.bound``). The two shares are a budget only:
when the limit is hit the result says so (``proven_optimal=False``); never a wrong plan.
"""

from __future__ import annotations

import time
from dataclasses import replace

from pipeline.planning.budget import Deadline
from pipeline.planning.errors import PlanningError, PlanningTimeoutError
from pipeline.planning.placed import PlacedPlan
from pipeline.planning.placement import PlacementProblem
from pipeline.planning.placement_asp import PlacementPlanner
from pipeline.planning.placement_model import PlacementPlannerBase
from pipeline.planning.placement_search import SearchPlacementPlanner, action_bound

__all__ = ["PortfolioPlacementPlanner"]

_SEARCH_SHARE = 0.75   # of the time limit, for the A* planner (the rest: clingo)


class PortfolioPlacementPlanner(PlacementPlannerBase):
    """A* first, clingo from A*'s proven bound when A* runs out of its share."""

    name = "portfolio-placement"

    def solve(self, problem: PlacementProblem, deadline: Deadline | None = None) -> PlacedPlan:
        cfg = self.config
        deadline = deadline or Deadline.start(cfg.time_limit_s)
        left = deadline.remaining()
        share = (replace(cfg, time_limit_s=left * _SEARCH_SHARE)
                 if left is not None and left > 0 else cfg)
        star: PlacedPlan | None = None
        began = time.perf_counter()
        try:
            star = SearchPlacementPlanner(self.workspace, share).solve(problem)
        except PlanningTimeoutError:
            star = None
        if star is not None and star.stats is not None and star.stats.proven_optimal:
            return star
        bound = action_bound(problem)
        if star is not None and star.stats is not None and star.stats.bound is not None:
            bound = max(bound, star.stats.bound.actions)
        spent = time.perf_counter() - began  # diagnostics only: A*'s share, then clingo's
        try:
            asp = PlacementPlanner(self.workspace, cfg).solve(problem, deadline, bound)
        except PlanningError:
            if star is None:
                raise
            return star
        if asp.stats is not None:
            st = asp.stats
            proven = None if star is None or star.stats is None else star.stats.bound
            first = st.first_plan_s + spent
            if star is not None and star.stats is not None:
                first = min(first, star.stats.first_plan_s)
            asp = replace(asp, stats=replace(
                st, first_plan_s=first,
                optimal_s=None if st.optimal_s is None else st.optimal_s + spent,
                bound=asp.cost if st.proven_optimal else proven))
        if star is None or asp.cost <= star.cost or (asp.stats is not None
                                                     and asp.stats.proven_optimal):
            return asp
        return star
