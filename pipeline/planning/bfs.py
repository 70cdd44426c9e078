"""The reference planner: breadth-first search over the states of :mod:`.model`.

It moves any object (no relevance pruning), uses no bound and knows nothing of ASP, so
its plan lengths are the optimum by construction; the property tests compare the ASP
planner against it on scenes small enough (the state space grows as ``2^objects``).
Actions are expanded in a fixed order (grasps by increasing id, then put-down, then give),
so the plan it returns is deterministic too.
"""

from __future__ import annotations

from collections import deque

from pipeline.kb import KnowledgeBase
from pipeline.planning.blockers import BlockingGraph
from pipeline.planning.errors import GoalUnreachableError, SearchLimitError, UnknownTargetError
from pipeline.planning.model import State
from pipeline.planning.plan import Action, Goal, Plan, SolverStats

__all__ = ["DEFAULT_MAX_STATES", "BfsPlanner"]

DEFAULT_MAX_STATES = 500_000


class BfsPlanner:
    """Optimal plans by exhaustive breadth-first search (small scenes only)."""

    name = "bfs"

    def __init__(self, max_states: int = DEFAULT_MAX_STATES) -> None:
        self.max_states = max_states

    def plan(self, kb: KnowledgeBase, target: int, goal: Goal = Goal.HOLD) -> Plan:
        if target not in kb.ids:
            raise UnknownTargetError(target, kb.ids)
        start = State.initial(kb)
        ids = sorted(kb.ids)
        parent: dict[State, tuple[State, Action, int] | None] = {start: None}
        frontier = deque([start])
        found: State | None = None
        while frontier:
            state = frontier.popleft()
            if state.reached(goal, target):
                found = state
                break
            for action, x in _moves(state, ids, target, goal):
                if state.violation(action, x, target) is not None:
                    continue
                nxt = state.apply(action, x)
                if nxt in parent:
                    continue
                parent[nxt] = (state, action, x)
                if len(parent) > self.max_states:
                    raise SearchLimitError(
                        f"breadth-first search for {target} gave up after {self.max_states} "
                        f"states ({len(ids)} objects); use the ASP planner for large scenes")
                frontier.append(nxt)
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
                            relevant=len(ids), solver_calls=1, models=1)
        return Plan.of(moves, target, goal, stats)


def _moves(state: State, ids: list[int], target: int, goal: Goal) -> list[tuple[Action, int]]:
    if state.holding is None:
        return [(Action.GRASP, x) for x in ids if state.on_table(x)]
    out = [(Action.PUTDOWN, state.holding)]
    if goal is Goal.GIVE:
        out.append((Action.GIVE, state.holding))
    return out
