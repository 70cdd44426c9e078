"""The reference planner: breadth-first search over the states of :mod:`.model`.

It moves any object (no relevance pruning), uses no bound and knows nothing of ASP, so
its plan lengths are the optimum by construction; the property tests compare the ASP
planner against it on scenes small enough (the state space grows as ``2^objects``).
Actions are expanded in a fixed order (grasps by increasing id, then put-down, then give),
so the plan it returns is deterministic too.
"""

from __future__ import annotations

from pipeline.kb import KnowledgeBase
from pipeline.planning.blockers import BlockingGraph
from pipeline.planning.budget import Deadline
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import (
    GoalUnreachableError,
    HorizonLimitError,
    MemoryLimitError,
    PlanningTimeoutError,
    SearchLimitError,
    UnknownTargetError,
)
from pipeline.planning.model import State
from pipeline.planning.plan import Action, Goal, Plan, SolverStats

__all__ = ["DEFAULT_MAX_STATES", "PAIR_BYTES", "STATE_BYTES", "BfsPlanner"]

DEFAULT_MAX_STATES = 500_000
# The memory estimate of one stored state: its record, its parent link and its entry in
# the visited map, plus each relation pair still in its fluent sets (measured with
# tracemalloc on wide and random scenes of 14 to 200 objects: 560 to 8,600 bytes a state,
# below this estimate).
STATE_BYTES = 800
PAIR_BYTES = 40


class BfsPlanner:
    """Optimal plans by exhaustive breadth-first search (small scenes only).

    It honours the limits of its :class:`PlannerConfig` (``max_horizon``: the search
    depth; ``time_limit_s``, checked before each expansion; ``memory_limit_mb``, against
    the estimated size of the stored states) and a state budget ``max_states``; the other
    fields are the ASP planner's (this reference never prunes and uses no bound).
    """

    name = "bfs"

    def __init__(self, config: PlannerConfig | None = None,
                 max_states: int = DEFAULT_MAX_STATES) -> None:
        self.config = config or PlannerConfig()
        self.max_states = max_states

    def plan(self, kb: KnowledgeBase, target: int, goal: Goal = Goal.HOLD) -> Plan:
        cfg = self.config
        deadline = Deadline.start(cfg.time_limit_s)
        goal = Goal(goal)
        if target not in kb.ids:
            raise UnknownTargetError(target, kb.ids)
        start = State.initial(kb)
        ids = sorted(kb.ids)
        budget = cfg.memory_limit_mb * 2**20
        used = _bytes(start)
        parent: dict[State, tuple[State, Action, int] | None] = {start: None}
        frontier = [start]
        found: State | None = None
        depth = 0
        while frontier and found is None:
            if cfg.max_horizon is not None and depth >= cfg.max_horizon:
                if any(s.reached(goal, target) for s in frontier):
                    break
                raise HorizonLimitError(target, cfg.max_horizon)
            following: list[State] = []
            for state in frontier:
                if state.reached(goal, target):
                    found = state
                    break
                if deadline.expired():
                    raise PlanningTimeoutError(target, cfg.time_limit_s or 0.0, depth,
                                               "breadth-first search")
                for action, x in _moves(state, ids, target, goal):
                    if state.violation(action, x, target) is not None:
                        continue
                    nxt = state.apply(action, x)
                    if nxt in parent:
                        continue
                    parent[nxt] = (state, action, x)
                    used += _bytes(nxt)
                    if len(parent) > self.max_states:
                        raise SearchLimitError(
                            f"breadth-first search for {target} gave up after "
                            f"{self.max_states} states ({len(ids)} objects); use the ASP "
                            "planner for large scenes")
                    if used > budget:
                        raise MemoryLimitError(
                            target, cfg.memory_limit_mb, used / 2**20,
                            f"breadth-first search over {len(ids)} objects (at depth "
                            f"{depth} and still growing, {len(parent)} states stored)")
                    following.append(nxt)
            if found is None:
                frontier = following
                depth += 1
        if found is None:
            found = next((s for s in frontier if s.reached(goal, target)), None)
        if found is None:
            raise GoalUnreachableError(
                f"no plan for {target}: breadth-first search exhausted all {len(parent)} "
                "reachable states")
        moves: list[tuple[Action, int]] = []
        node: State = found
        while (link := parent[node]) is not None:
            node, action, x = link
            moves.append((action, x))
        moves.reverse()
        stats = SolverStats(planner=self.name, horizon=len(moves),
                            lower_bound=BlockingGraph.from_kb(kb).lower_bound(target, goal),
                            movable=len(ids), solver_calls=1, models=1)
        return Plan.of(moves, target, goal, stats)


def _bytes(state: State) -> int:
    return STATE_BYTES + PAIR_BYTES * (len(state.behind) + len(state.above))


def _moves(state: State, ids: list[int], target: int, goal: Goal) -> list[tuple[Action, int]]:
    if state.holding is None:
        return [(Action.GRASP, x) for x in ids if state.on_table(x)]
    out = [(Action.PUTDOWN, state.holding)]
    if goal is Goal.GIVE:
        out.append((Action.GIVE, state.holding))
    return out
