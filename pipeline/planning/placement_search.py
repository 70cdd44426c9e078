"""Optimal placement planning by search: fewest actions, then the shortest arm travel.

:class:`SearchPlacementPlanner` plans on the same :class:`~.placement.PlacementProblem`
and the same rules as the ASP planner (:mod:`.placement_model`), over the states of the
table (where every object is; fetched targets are gone) with the lexicographic cost
(actions, arm travel in mm) of :class:`~.placed.PlanCost`. Every edge is one move (a
grasp and a put-down: 2 actions, the travel to both places) or a fetch (1 action, 2
with the hand-over; the travel to the grasp). The admissible bound is
:func:`~.placement_bound.heuristic` (order-aware matchings of the movers to final
places).

Four phases (``docs/planning.md``, "Placement mode: the A* planner"):

1. a first plan: the depth-first search of phase 2 with the budget 4, then 8 actions
   over the start's bound (100 expansions each), then a best-first search on half the
   cost so far plus the weaker bound (the matching without its order constraints, up to
   1,000 expansions), then depth-first with any number of actions; that plan shortened
   (detours dropped wherever it stays legal);
2. the fewest actions: depth-first search with the bound's actions as the budget, from
   the bound of the start state up to the first plan's actions (each budget searched to
   the end without a plan is a proof that no plan has that few actions; a plan found
   has the fewest actions and replaces the first); each budget is first tried by a
   limited discrepancy search (the same order of children, at most two passed over
   along a path, 500 expansions), which finds a plan that one or two early wrong
   choices hide from the depth-first order;
3. when the plan's travel is above the start's bound: cheaper rests of it, from the
   last move back (an A* on the full bound from the state before each move, pruning
   what cannot beat that rest, at most 3,000 bounds each; the first that runs out
   without a proof ends it); each one found replaces the rest;
4. the least travel: A*, ordered by (actions, travel) of ``g + h``, pruning every state
   that cannot beat the best plan so far (ties: the deeper first, then the order of
   generation, so plans are deterministic), re-opening a state reached more cheaply; the
   full bound of a popped state stops as soon as it shows the state cannot beat the best
   plan (the cutoffs of :func:`~.placement_bound.heuristic`); the first goal popped, or
   the best plan when nothing cheaper is left, is optimal.

The search is stopped by ``config.time_limit_s`` (:class:`PlanningTimeoutError` before a
plan; after one, the best plan with ``proven=False`` and the bound proven so far) and by
``config.memory_limit_mb`` (:class:`MemoryLimitError`, on the estimated size of the
stored states).
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

from pipeline.planning.budget import Deadline
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import HorizonLimitError, MemoryLimitError, PlanningTimeoutError
from pipeline.planning.placed import Move, PlacedPlan, PlacementStats, PlanCost, placed_plan
from pipeline.planning.placement import PlacementProblem
from pipeline.planning.placement_bound import (
    GONE,
    BoundCache,
    Tables,
    cheap_bound,
    heuristic,
    occupied,
)
from pipeline.planning.placement_model import PlacementPlannerBase
from pipeline.planning.plan import SolverStats

__all__ = ["SearchPlacementPlanner", "SearchResult", "action_bound", "search_placement"]

_STATE_BYTES = 400    # estimated bytes per stored state (tuple, dict entries, heap item)
# the first plan: (actions over the start's bound, expansions; None: ``first_budget``)
_FIRST: tuple[tuple[int, int | None], ...] = ((4, 100), (8, 100), (10**6, None))
_GUIDED = 1000        # expansions of the guided best-first search for a first plan
_DISCREPANCIES = 2    # children passed over along a path by the discrepancy search
_DISCREPANCY_EXPANSIONS = 500   # its expansions per action budget
_REST_BOUNDS = 3000   # full bounds of each search for a cheaper rest of the best plan


@dataclass(frozen=True, slots=True)
class SearchResult:
    """The optimal moves, their cost, and the search's counts."""

    moves: tuple[Move, ...]
    actions: int
    travel_mm: int
    expanded: int
    generated: int
    lower_bound: tuple[int, int]   # h of the initial state
    proven: bool = True            # optimal (False: the time limit ended the proof)
    bound: tuple[int, int] = (0, 0)  # the cost no plan beats (= the cost when proven)
    first_s: float = field(default=0.0, compare=False)  # diagnostics: to the first plan


def _graspable(tb: Tables, pos: tuple[int, ...], occ: dict[int, int], x: int) -> bool:
    """Whether object ``x`` can be grasped in ``pos`` (``occ``: :func:`occupied`) once
    the plan goes on (:func:`_over` false): on the table, within reach, nothing at a
    place that blocks its own."""
    src = pos[x]
    if src == GONE or not tb.reach[src]:
        return False
    return not any(loc in occ for loc in tb.blocked_by[src])


def _over(tb: Tables, pos: tuple[int, ...]) -> bool:
    """Whether no action may follow: goal hold, a target fetched (the plan ends with
    that grasp)."""
    return tb.hold and any(pos[t] == GONE for t in tb.targets)


def _puttable(tb: Tables, pos: tuple[int, ...], occ: dict[int, int], x: int, d: int) -> bool:
    """Whether ``x``, grasped, can be put down at location ``d``: not where it was, free,
    nothing (else) at a conflicting location, its support at home (``d`` one of
    ``fits[x]``, checked by the caller)."""
    if d == pos[x] or d in occ:
        return False
    if any(occ.get(m, x) != x for m in tb.conflicting[d]):
        return False
    s = tb.support[d]
    return s == GONE or pos[s] == tb.home[s]


def _successors(tb: Tables, pos: tuple[int, ...]) -> list[tuple[Move, tuple[int, ...], int, int]]:
    """Every legal move from ``pos``: (move, next state, actions, travel)."""
    out: list[tuple[Move, tuple[int, ...], int, int]] = []
    if _over(tb, pos):
        return out
    occ = occupied(pos)
    for x, src in enumerate(pos):
        if not _graspable(tb, pos, occ, x):
            continue
        if x in tb.targets:
            nxt = (*pos[:x], GONE, *pos[x + 1:])
            out.append((("fetch", tb.ids[x], None), nxt, tb.per_target, tb.travel[src]))
        for d in tb.fits[x]:
            if _puttable(tb, pos, occ, x, d):
                nxt = (*pos[:x], d, *pos[x + 1:])
                out.append((("move", tb.ids[x], tb.keys[d]), nxt, 2,
                            tb.travel[src] + tb.travel[d]))
    return out


def _step(tb: Tables, pos: tuple[int, ...], mv: Move) -> tuple[int, ...] | None:
    """The state after ``mv`` from ``pos`` (``None``: not legal there): the rules of
    :func:`_successors` for one move."""
    kind, xid, dest = mv
    x = tb.index[xid]
    occ = occupied(pos)
    if _over(tb, pos) or not _graspable(tb, pos, occ, x):
        return None
    if kind == "fetch":
        return (*pos[:x], GONE, *pos[x + 1:]) if x in tb.targets else None
    d = tb.loc_index[str(dest)]
    if not (tb.fits_mask[x] >> d & 1 and _puttable(tb, pos, occ, x, d)):
        return None
    return (*pos[:x], d, *pos[x + 1:])


def _shorten(tb: Tables, moves: tuple[Move, ...], deadline: Deadline) -> tuple[Move, ...]:
    """``moves`` without the detours it can do without: an object's move dropped (it
    waits for its next one) or sent straight to its next destination, wherever the plan
    stays legal and reaches the goal (the first plan of phase 1 has no action budget)."""
    def legal(plan: list[Move]) -> bool:
        pos = tuple(tb.home)
        for mv in plan:
            nxt = _step(tb, pos, mv)
            if nxt is None:
                return False
            pos = nxt
        return _is_goal(tb, pos)

    out = list(moves)
    changed = True
    while changed and not deadline.expired():
        changed = False
        i = 0
        while i < len(out) and not deadline.expired():
            x = out[i][1]
            j = next((k for k in range(i + 1, len(out)) if out[k][1] == x), None)
            if out[i][0] == "move" and j is not None:
                for cand in ([*out[:i], *out[i + 1:]],
                             [*out[:i], out[j], *out[i + 1:j], *out[j + 1:]]):
                    if legal(cand):
                        out, changed = cand, True
                        break
                else:
                    i += 1
            else:
                i += 1
    return tuple(out)


def _is_goal(tb: Tables, pos: tuple[int, ...]) -> bool:
    if any(pos[t] != GONE for t in tb.targets):
        return False
    return all(pos[x] == tb.home[x] for x in tb.returning)


def _path(parent: dict[tuple[int, ...], tuple[tuple[int, ...], Move] | None],
          pos: tuple[int, ...]) -> tuple[Move, ...]:
    moves: list[Move] = []
    link = parent[pos]
    while link is not None:
        prev, mv = link
        moves.append(mv)
        link = parent[prev]
    return tuple(reversed(moves))


def _fewest_actions(tb: Tables, budget: int, deadline: Deadline,
                    h: dict[tuple[int, ...], tuple[int, int]], exact: set[tuple[int, ...]],
                    cache: BoundCache, max_states: int, max_expanded: int | None = None
                    ) -> tuple[tuple[Move, ...] | None, bool, int]:
    """A plan of at most ``budget`` actions by depth-first search (children cheapest
    ``g`` plus the cheap bound's travel first), pruning every state whose bound's actions
    (:func:`~.placement_bound.within`) exceed the budget
    and every state reached before with no more actions: (the plan or ``None``, whether
    the search ended without the time, memory or ``max_expanded`` limit, states
    expanded). Without a plan and ended, no plan has ``budget`` actions or fewer.
    ``h``, ``exact``: the bounds computed so far (shared with A*); ``cache``: what
    :func:`~.placement_bound.within` decided of each state (shared by every budget)."""
    start = tuple(tb.home)
    seen: dict[tuple[int, ...], int] = {start: 0}
    stack: list[tuple[tuple[int, ...], int, int, tuple[Move, ...]]] = [(start, 0, 0, ())]
    expanded = 0
    while stack:
        if deadline.expired() or len(seen) > max_states or expanded == max_expanded:
            return None, False, expanded
        pos, ga, gt, path = stack.pop()
        expanded += 1
        kids: list[tuple[int, int, int, int, int, tuple[int, ...], tuple[Move, ...]]] = []
        for mv, nxt, da, dt in _successors(tb, pos):
            na = ga + da
            if seen.get(nxt, budget + 1) <= na:
                continue
            seen[nxt] = na
            if _is_goal(tb, nxt):
                if na <= budget:
                    return (*path, mv), True, expanded
                continue
            hn = h.get(nxt)
            if hn is not None and nxt in exact:
                if na + hn[0] > budget:
                    continue
            elif not cache.within(tb, nxt, budget - na):
                continue
            if hn is None:
                hn = h[nxt] = cheap_bound(tb, nxt)
            kids.append((na + hn[0], gt + dt + hn[1], len(kids), na, gt + dt, nxt,
                         (*path, mv)))
        kids.sort(reverse=True)
        stack.extend((k[5], k[3], k[4], k[6]) for k in kids)
    return None, True, expanded


def _guided(tb: Tables, deadline: Deadline, max_expanded: int) -> tuple[Move, ...] | None:
    """A first plan, not necessarily short: best-first search on half the cost so far
    plus the weaker bound (:func:`~.placement_bound.heuristic` without the order
    constraints and the one-more shapes), at most ``max_expanded`` states expanded (ties:
    the order of generation)."""
    start = tuple(tb.home)
    parent: dict[tuple[int, ...], tuple[tuple[int, ...], Move] | None] = {start: None}
    g = {start: (0, 0)}
    h0 = heuristic(tb, start, one_more=False, ordered=False)
    heap = [(h0[0], h0[1], 0, start)]
    counter = 0
    for _ in range(max_expanded):
        if not heap or deadline.expired():
            return None
        *_, pos = heapq.heappop(heap)
        if _is_goal(tb, pos):
            return _path(parent, pos)
        ga, gt = g[pos]
        for mv, nxt, da, dt in _successors(tb, pos):
            if nxt in g:
                continue
            g[nxt] = (ga + da, gt + dt)
            parent[nxt] = (pos, mv)
            hn = heuristic(tb, nxt, one_more=False, ordered=False)
            counter += 1
            heapq.heappush(heap, ((ga + da) // 2 + hn[0], (gt + dt) // 2 + hn[1], counter,
                                  nxt))
    return None


def _discrepancies(tb: Tables, budget: int, deadline: Deadline, cache: BoundCache,
                   max_expanded: int) -> tuple[Move, ...] | None:
    """A plan of at most ``budget`` actions by limited discrepancy search: the
    depth-first search of :func:`_fewest_actions` (the same pruning, the same order of
    children) that may pass over at most ``k`` children in all along a path (taking the
    ``i``-th child passes over ``i``), for ``k`` = 0 to ``_DISCREPANCIES``; at most
    ``max_expanded`` states expanded. It finds a plan that the depth-first order reaches
    late because of one or two early wrong choices; not finding one proves nothing."""
    start = tuple(tb.home)
    expanded = 0

    def kids(pos: tuple[int, ...], ga: int, gt: int
             ) -> Iterator[tuple[int, int, tuple[int, ...], Move, bool]]:
        """The children within the budget, cheapest ``g`` plus the cheap bound first
        (ties: the order of generation); ``within`` asked lazily, only of the children
        the caller takes (at most ``k + 1``)."""
        out: list[tuple[int, int, int, int, int, tuple[int, ...], Move]] = []
        for mv, nxt, da, dt in _successors(tb, pos):
            na = ga + da
            if _is_goal(tb, nxt):
                if na <= budget:
                    yield na, gt + dt, nxt, mv, True
                    return
                continue
            if na > budget:
                continue
            hn = cheap_bound(tb, nxt)
            out.append((na + hn[0], gt + dt + hn[1], len(out), na, gt + dt, nxt, mv))
        out.sort()
        for *_, na, nt, nxt, mv in out:
            if cache.within(tb, nxt, budget - na):
                yield na, nt, nxt, mv, False

    def go(pos: tuple[int, ...], ga: int, gt: int, k: int,
           seen: dict[tuple[int, ...], tuple[int, int]]) -> list[Move] | None:
        nonlocal expanded
        if expanded >= max_expanded or deadline.expired():
            return None
        expanded += 1
        for i, (na, nt, nxt, mv, goal) in enumerate(kids(pos, ga, gt)):
            if i > k:
                break
            if goal:
                return [mv]
            old = seen.get(nxt)
            if old is not None and old[0] <= na and old[1] >= k - i:
                continue
            seen[nxt] = (na, k - i)
            rest = go(nxt, na, nt, k - i, seen)
            if rest is not None:
                return [mv, *rest]
        return None

    for k in range(_DISCREPANCIES + 1):
        plan = go(start, 0, 0, k, {start: (0, k)})
        if plan is not None:
            return tuple(plan)
    return None


def _cheaper_rest(tb: Tables, pos: tuple[int, ...], actions: int, travel: int,
                  deadline: Deadline) -> tuple[tuple[Move, ...] | None, bool]:
    """A way from ``pos`` to the goal cheaper than ``(actions, travel)``, where no way
    has fewer than ``actions`` actions (the rest of a plan with the fewest): A* on the
    full bound told so, pruning what cannot be cheaper, at most ``_REST_BOUNDS`` bounds.
    (The moves or ``None``, and whether the search ended: no cheaper way.)"""
    g = {pos: (0, 0)}
    parent: dict[tuple[int, ...], tuple[tuple[int, ...], Move] | None] = {pos: None}
    heap = [(*heuristic(tb, pos, at_least=actions), 0, 0, 0, pos)]
    count = 0
    while heap:
        fa, ft, na, nt, _, p = heapq.heappop(heap)
        if (fa, ft) >= (actions, travel):
            return None, True
        if g[p] != (-na, -nt):
            continue
        if _is_goal(tb, p):
            return _path(parent, p), True
        for mv, nxt, da, dt in _successors(tb, p):
            c = (da - na, dt - nt)
            if c[0] > actions or g.get(nxt, (actions + 1, 0)) <= c:
                continue
            if count >= _REST_BOUNDS or deadline.expired():
                return None, False
            count += 1
            left = (actions - c[0], travel - c[1])
            hn = heuristic(tb, nxt, cutoff=left[0], travel_cutoff=left[1], at_least=left[0])
            if (c[0] + hn[0], c[1] + hn[1]) >= (actions, travel):
                continue
            g[nxt] = c
            parent[nxt] = (p, mv)
            heapq.heappush(heap, (c[0] + hn[0], c[1] + hn[1], -c[0], -c[1], count, nxt))
    return None, True


def _cheaper(tb: Tables, moves: tuple[Move, ...], deadline: Deadline) -> tuple[Move, ...]:
    """``moves`` (a plan with the fewest actions) with cheaper rests where
    :func:`_cheaper_rest` finds them, from the last move back, until a search ends
    without a proof (or the first move)."""
    states = [tuple(tb.home)]
    for mv in moves:
        nxt = _step(tb, states[-1], mv)
        assert nxt is not None
        states.append(nxt)
    for k in range(len(moves) - 1, -1, -1):
        total, done = _cost(tb, moves), _cost(tb, moves[:k])
        rest, ended = _cheaper_rest(tb, states[k], total[0] - done[0], total[1] - done[1],
                                    deadline)
        if rest is not None:
            moves = moves[:k] + rest
        elif not ended:
            break
    return moves


def _cost(tb: Tables, moves: tuple[Move, ...]) -> tuple[int, int]:
    pos = list(tb.home)
    li = {k: i for i, k in enumerate(tb.keys)}
    oi = {x: i for i, x in enumerate(tb.ids)}
    actions = travel = 0
    for kind, x, dest in moves:
        i = oi[x]
        travel += tb.travel[pos[i]]
        if kind == "move":
            assert dest is not None
            pos[i] = li[dest]
            actions += 2
            travel += tb.travel[pos[i]]
        else:
            pos[i] = GONE
            actions += tb.per_target
    return actions, travel


def action_bound(problem: PlacementProblem) -> int:
    """The fewest actions any plan of ``problem`` can have, by the A* bound of the start
    (at least :meth:`PlacementProblem.lower_bound`; more when the blockers cannot all go
    straight to final places)."""
    tb = Tables(problem)
    return heuristic(tb, tuple(tb.home))[0]


def search_placement(problem: PlacementProblem, config: PlannerConfig | None = None,
                     deadline: Deadline | None = None,
                     first_budget: int = 100_000) -> SearchResult:
    """The optimal moves of ``problem`` (see the module doc). ``first_budget``: the
    expansions of the last search for a first plan (any number of actions).

    When the time limit ends the search after a first plan, that plan comes back with
    ``proven=False`` and the bound A* had proven; otherwise raises
    :class:`PlanningTimeoutError`. Raises :class:`MemoryLimitError`, or
    :class:`HorizonLimitError` when no plan exists (within ``config.max_horizon``
    actions).
    """
    cfg = config or PlannerConfig()
    deadline = deadline or Deadline.start(cfg.time_limit_s)
    tb = Tables(problem)
    target = problem.goal.targets[0]
    start = tuple(tb.home)
    h0 = heuristic(tb, start)
    cap = cfg.max_horizon
    began = time.perf_counter()  # diagnostics only
    max_states = int(cfg.memory_limit_mb * 2**20 / _STATE_BYTES)
    # the best bound known of each state; ``exact``: the full heuristic computed (A*
    # pushes a state with the cheap bound and re-pushes it when the full one is larger)
    h: dict[tuple[int, ...], tuple[int, int]] = {start: h0}
    exact: set[tuple[int, ...]] = {start}
    cache = BoundCache()
    # phase 1: a first plan, by depth-first search with ever looser budgets
    best: tuple[Move, ...] | None = None
    for extra, limit in _FIRST:
        budget = h0[0] + extra if cap is None else min(h0[0] + extra, cap)
        if limit is None and not deadline.expired():   # before the last resort
            best = _guided(tb, deadline, _GUIDED)
            if best is not None and (cap is None or _cost(tb, best)[0] <= cap):
                break
        best, _, _ = _fewest_actions(tb, budget, deadline, h, exact, cache, max_states,
                                     first_budget if limit is None else limit)
        if best is not None or deadline.expired():
            break
    if best is not None and _cost(tb, best)[0] > h0[0]:
        best = _shorten(tb, best, deadline)
    first_s = time.perf_counter() - began
    best_cost = None if best is None else _cost(tb, best)
    # phase 2: the fewest actions, budget by budget (each exhausted one is a proof)
    fewest = h0[0]
    last = min(cap if cap is not None else 4 * len(tb.ids) + 2 * len(tb.targets),
               best_cost[0] - 2 if best_cost is not None else 10**9)
    while fewest <= last:
        plan = _discrepancies(tb, fewest, deadline, cache, _DISCREPANCY_EXPANSIONS)
        ended = plan is not None
        if plan is None:
            plan, ended, _ = _fewest_actions(tb, fewest, deadline, h, exact, cache,
                                             max_states)
        if plan is not None:
            if best is None:
                first_s = time.perf_counter() - began
            best, best_cost = plan, _cost(tb, plan)
            break
        if not ended:
            break
        fewest += 2
    if best is not None and best_cost is not None and best_cost > (fewest, h0[1]):
        best = _cheaper(tb, best, deadline)   # the same actions, perhaps less travel
        best_cost = _cost(tb, best)
    g: dict[tuple[int, ...], tuple[int, int]] = {start: (0, 0)}
    parent: dict[tuple[int, ...], tuple[tuple[int, ...], Move] | None] = {start: None}
    closed: set[tuple[int, ...]] = set()
    counter = 0
    heap: list[tuple[int, int, int, int, int, tuple[int, ...]]] = [
        (h0[0], h0[1], 0, 0, counter, start)]
    expanded = 0

    def worse(f: tuple[int, int]) -> bool:
        """No better than the first plan, or over the horizon cap."""
        return (best_cost is not None and f >= best_cost) or (cap is not None and f[0] > cap)

    while heap:
        if deadline.expired():
            bound = (heap[0][0], heap[0][1])
            if best is None or best_cost is None:
                raise PlanningTimeoutError(target, cfg.time_limit_s or 0.0, bound[0],
                                           "A* search")
            return SearchResult(best, *best_cost, expanded, counter, h0, False,
                                max(min(bound, best_cost), (fewest, 0)), first_s)
        _fa, _ft, nga, ngt, _, pos = heapq.heappop(heap)
        ga, gt = -nga, -ngt
        if pos in closed or (ga, gt) != g[pos]:
            continue  # stale: reached more cheaply since
        if pos not in exact:
            cutoff = tcut = None
            if best_cost is not None:
                cutoff, tcut = best_cost[0] - ga, best_cost[1] - gt
            full = heuristic(tb, pos, cutoff=cutoff, travel_cutoff=tcut,
                             at_least=fewest - ga)
            # exact unless weakened for a state pruned anyway (the cutoffs)
            if cutoff is None or tcut is None or full < (cutoff, tcut):
                exact.add(pos)
            if full > h[pos]:
                h[pos] = full
                f = (ga + full[0], gt + full[1])
                if not worse(f):
                    counter += 1
                    heapq.heappush(heap, (*f, nga, ngt, counter, pos))
                continue
        closed.add(pos)
        if _is_goal(tb, pos):
            return SearchResult(_path(parent, pos), ga, gt, expanded, counter, h0, True,
                                (ga, gt), first_s if best is not None else
                                time.perf_counter() - began)
        expanded += 1
        if len(g) > max_states:
            raise MemoryLimitError(
                target, cfg.memory_limit_mb, len(g) * _STATE_BYTES / 2**20,
                f"the A* search's {len(g):,} stored states (about {_STATE_BYTES} bytes each)")
        hp = h[pos]
        for mv, nxt, da, dt in _successors(tb, pos):
            cand = (ga + da, gt + dt)
            old = g.get(nxt)
            if old is not None and old <= cand:
                continue
            hn = h.get(nxt)
            if hn is None:   # no plan has fewer than ``fewest`` actions (phase 2)
                hn = cheap_bound(tb, nxt)
                hn = (max(hn[0], fewest - cand[0]), hn[1])
            # pathmax: h(next) >= h(pos) - cost(pos, next) for any admissible h
            hn = h[nxt] = max(hn, (hp[0] - da, hp[1] - dt))
            if worse((cand[0] + hn[0], cand[1] + hn[1])):
                continue
            g[nxt] = cand
            parent[nxt] = (pos, mv)
            closed.discard(nxt)
            counter += 1
            heapq.heappush(heap, (cand[0] + hn[0], cand[1] + hn[1], -cand[0], -cand[1],
                                  counter, nxt))
    if best is not None and best_cost is not None:   # nothing cheaper exists
        return SearchResult(best, *best_cost, expanded, counter, h0, True, best_cost,
                            first_s)
    raise HorizonLimitError(target, cfg.max_horizon or 0, problem.lower_bound())


class SearchPlacementPlanner(PlacementPlannerBase):
    """Placement plans from A* search (see the module doc); optimal like the ASP
    planner's, proven by the search itself."""

    name = "astar-placement"

    def solve(self, problem: PlacementProblem, deadline: Deadline | None = None) -> PlacedPlan:
        began = time.perf_counter()  # diagnostics only
        r = search_placement(problem, self.config, deadline)
        total = time.perf_counter() - began
        stats = SolverStats(planner=self.name, horizon=r.actions,
                            lower_bound=problem.lower_bound(), movable=len(problem.objects),
                            solver_calls=1, models=1, choices=r.expanded,
                            solve_time_s=total, total_time_s=total)
        return placed_plan(problem, r.moves, PlacementStats(
            stats, r.proven, r.first_s, total if r.proven else None, PlanCost(*r.bound)))
