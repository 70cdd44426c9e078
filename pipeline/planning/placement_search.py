"""Optimal placement planning by A* search: fewest actions, then the shortest arm travel.

:class:`SearchPlacementPlanner` plans on the same :class:`~.placement.PlacementProblem`
and the same rules as the ASP planner (:mod:`.placement_model`), by A* over the states of
the table (where every object is; fetched targets are gone) with the lexicographic cost
(actions, arm travel in mm) of :class:`~.placed.PlanCost`. Every edge is one move (a
grasp and a put-down: 2 actions, the travel to both places) or a fetch (1 action, 2
with the hand-over; the travel to the grasp).

The heuristic (``docs/planning.md``, "Placement mode: the A* planner") is admissible:

- every object that transitively blocks a target still on the table (``B``, from the
  objects' current places) moves at least once, each remaining target is fetched: at
  least ``2 |B| + per_target * targets`` actions; with ``restore``, each returning
  object away from home (or in ``B``) also goes back;
- a plan with exactly that many actions moves each object of ``B`` exactly once and
  nothing else, so every one goes to its final place: distinct places, none occupied by
  or overlapping an object that does not move, no support that moves, and (goal
  ``hold``) none in front of or on the target, which is grasped last. The cheapest such
  assignment (a minimum-cost bipartite matching, ``scipy.optimize.linear_sum_assignment``)
  bounds the travel of those plans; when no such assignment exists, every plan needs at
  least one more move (2 more actions), and the travel bound falls back to each
  object's nearest place.

A* pops states by (actions, travel) of ``g + h`` (ties: the deeper first, then the
order of generation, so plans are deterministic) and re-opens a state reached more
cheaply, so the first goal popped is optimal. The search is stopped by
``config.time_limit_s`` (:class:`PlanningTimeoutError`) and by ``config.memory_limit_mb``
(:class:`MemoryLimitError`, on the estimated size of the stored states).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from pipeline.planning.budget import Deadline
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import HorizonLimitError, MemoryLimitError, PlanningTimeoutError
from pipeline.planning.placed import Move, PlacedPlan, PlacementStats, PlanCost, placed_plan
from pipeline.planning.placement import PlacementProblem
from pipeline.planning.placement_model import PlacementPlannerBase
from pipeline.planning.plan import Goal, SolverStats

__all__ = ["SearchPlacementPlanner", "SearchResult", "action_bound", "search_placement"]

_GONE = -1            # a fetched target's place
_BIG = 10**12         # a forbidden pair of the matching
_STATE_BYTES = 400    # estimated bytes per stored state (tuple, dict entries, heap item)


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


class _Tables:
    """The problem as arrays: objects ``0..n-1`` (``ids``), locations ``0..m-1``."""

    def __init__(self, problem: PlacementProblem) -> None:
        self.ids = tuple(problem.objects)
        oi = {x: i for i, x in enumerate(self.ids)}
        self.keys = tuple(problem.locations)
        li = {k: i for i, k in enumerate(self.keys)}
        m = len(self.keys)
        locs = [problem.locations[k] for k in self.keys]
        self.travel = [lc.travel_mm for lc in locs]
        self.travel_np = np.array(self.travel, dtype=np.int64)
        self.reach = [lc.reachable for lc in locs]
        self.blocked_by = [tuple(li[a] for a in problem.blocked_by.get(k, ()))
                           for k in self.keys]
        self.conflicting = [tuple(li[a] for a in problem.conflicting.get(k, ()))
                            for k in self.keys]
        self.conflict_np = np.zeros((m, m), dtype=bool)
        for a, b in problem.conflicts:
            self.conflict_np[li[a], li[b]] = True
        # (a, b): an object at ``a`` blocks one at ``b``, or ``a`` is ``b``, or they
        # overlap: nothing may be put at ``a`` while an object stands at ``b``
        self.keepout_np = self.conflict_np | np.eye(m, dtype=bool)
        for a, b in problem.blocks:
            self.keepout_np[li[a], li[b]] = True
        self.support = [oi[problem.support[k]] if k in problem.support else -1
                        for k in self.keys]
        self.home = tuple(li[f"home({x})"] for x in self.ids)
        self.fits = [tuple(li[k] for k in problem.fits.get(x, ())) for x in self.ids]
        self.fits_np = np.zeros((len(self.ids), m), dtype=bool)
        for x, f in enumerate(self.fits):
            self.fits_np[x, list(f)] = True
        self.min_put = [min((self.travel[d] for d in f), default=0) for f in self.fits]
        # the locations whose support is each object (on(Y), a home on Y)
        self.on_np = np.zeros((len(self.ids), m), dtype=bool)
        for d, y in enumerate(self.support):
            if y >= 0:
                self.on_np[y, d] = True
        g = problem.goal
        self.targets = tuple(oi[t] for t in g.targets)
        self.hold = g.goal is Goal.HOLD
        self.per_target = 1 if self.hold else 2
        self.returning = frozenset(oi[x] for x in problem.returning)


def _occupied(pos: tuple[int, ...]) -> dict[int, int]:
    return {loc: i for i, loc in enumerate(pos) if loc != _GONE}


def _blockers(tb: _Tables, pos: tuple[int, ...], occ: dict[int, int]) -> tuple[list[int], set[int]]:
    """The targets still on the table, and with them the objects blocking them
    (transitively, from the current places)."""
    left = [t for t in tb.targets if pos[t] != _GONE]
    seen = set(left)
    todo = list(left)
    while todo:
        x = todo.pop()
        for loc in tb.blocked_by[pos[x]]:
            y = occ.get(loc)
            if y is not None and y not in seen:
                seen.add(y)
                todo.append(y)
    return left, seen


def _cheap(tb: _Tables, pos: tuple[int, ...]) -> tuple[int, int]:
    """The plain bound: each blocker moved once to its nearest place (no matching)."""
    occ = _occupied(pos)
    left, seen = _blockers(tb, pos, occ)
    movers = seen - set(left)
    actions = 2 * len(movers) + tb.per_target * len(left)
    travel = (sum(tb.travel[pos[t]] for t in left)
              + sum(tb.travel[pos[x]] + tb.min_put[x] for x in movers))
    if tb.returning:
        a, t = _restore_extra(tb, pos, seen)
        return actions + a, travel + t
    return actions, travel


def _restore_extra(tb: _Tables, pos: tuple[int, ...], seen: set[int]) -> tuple[int, int]:
    """With ``restore``: the moves (in actions) and travel still needed to bring the
    returning objects back, beyond the blockers' first moves."""
    actions = travel = 0
    for x in sorted(tb.returning):
        if pos[x] == _GONE:
            continue
        home = tb.home[x]
        if x in seen and pos[x] == home:   # out of the way, then back: one more move
            actions += 2
            travel += tb.travel[home] + tb.min_put[x]
        elif x in seen:                    # its last put-down is at home, not nearer
            travel += tb.travel[home] - tb.min_put[x]
        elif pos[x] != home:               # back home: one move
            actions += 2
            travel += tb.travel[home] + tb.travel[pos[x]]
    return actions, travel


def _heuristic(tb: _Tables, pos: tuple[int, ...], one_more: bool = True) -> tuple[int, int]:
    """A lower bound on the (actions, travel) of any way from ``pos`` to the goal (the
    module doc): the matching of the blockers to final places, with one extra move when
    there is none."""
    if tb.returning:
        return _cheap(tb, pos)
    occ = _occupied(pos)
    left, seen = _blockers(tb, pos, occ)
    movers = sorted(seen - set(left))
    actions = 2 * len(movers) + tb.per_target * len(left)
    base = (sum(tb.travel[pos[t]] for t in left)
            + sum(tb.travel[pos[x]] for x in movers))
    if not movers:
        return actions, base
    later = _later(tb, pos, occ, seen)
    m0 = _assign(tb, pos, occ, movers, seen, later=later)
    if m0 is not None:
        return actions, base + m0
    one = _one_more(tb, pos, occ, movers, seen, later) if one_more else None
    if one is not None:
        return actions + 2, base + one
    return actions + (4 if one_more else 2), base + sum(tb.min_put[x] for x in movers)


def _later(tb: _Tables, pos: tuple[int, ...], occ: dict[int, int], seen: set[int],
           skip: frozenset[int] = frozenset()) -> dict[int, np.ndarray]:
    """For each object of ``seen`` that blocks others of ``seen`` (transitively, from
    the current places): the places its put-down must keep clear of, because each object
    it blocks is still standing where it is now when it moves (it can only be grasped
    after it): those places, what blocks them and what overlaps them. ``skip``: objects
    left out (a target that may move first)."""
    direct: dict[int, set[int]] = {}
    for y in seen:
        if y in skip:
            continue
        for loc in tb.blocked_by[pos[y]]:
            x = occ.get(loc)
            if x is not None and x in seen and x != y:
                direct.setdefault(x, set()).add(y)
    out: dict[int, np.ndarray] = {}
    for x in direct:
        down: set[int] = set()
        todo = [x]
        while todo:
            for y in direct.get(todo.pop(), ()):
                if y not in down:
                    down.add(y)
                    todo.append(y)
        down.discard(x)
        if down:
            out[x] = np.asarray(tb.keepout_np[:, [pos[y] for y in sorted(down)]].any(axis=1))
    return out


def _static(tb: _Tables, pos: tuple[int, ...], occ: dict[int, int], moving: set[int],
            seen: set[int], target_moves: bool) -> np.ndarray:
    """The places no put-down may use while the objects outside ``moving`` stay where
    they are (goal hold: the target too, unless it moves): occupied or overlapping."""
    static = np.zeros(len(tb.keys), dtype=bool)
    for loc, y in occ.items():
        if y in moving or (y in seen and (not tb.hold or target_moves)):
            continue
        static[loc] = True
    return np.asarray(static | tb.conflict_np[:, static].any(axis=1))


def _assign(tb: _Tables, pos: tuple[int, ...], occ: dict[int, int], movers: list[int],
            seen: set[int], extra: int | None = None, twice: int | None = None,
            target_moves: bool = False,
            later: dict[int, np.ndarray] | None = None) -> int | None:
    """The least travel of the final put-downs of ``movers`` (and of ``extra``, an
    object that does not block but moves once), each to a distinct final place, when
    nothing else moves (``None``: no such places); ``later`` (:func:`_later`): where
    each mover moved once must not go. ``twice``: the mover that moves
    twice (it may end where it is now, or hold up another mover put on it).
    ``target_moves`` (goal hold): the target moves once before it is fetched (it is not
    in the way, and nothing need keep clear of its place)."""
    rows = list(movers) if extra is None else [*movers, extra]
    moving = set(rows)
    bad = _static(tb, pos, occ, moving, seen, target_moves)
    if tb.hold and not target_moves:
        for t in tb.targets:
            if pos[t] != _GONE:
                bad[list(tb.blocked_by[pos[t]])] = True
    # a top (or any place) on an object that moves away for good is no final place
    for y in moving:
        if pos[y] == tb.home[y] and y != twice:
            bad |= tb.on_np[y]
    for y in seen - moving:  # the targets left leave (give) or are grasped last (hold)
        bad |= tb.on_np[y]
    for y, loc in enumerate(pos):
        if loc != _GONE and loc != tb.home[y] and y not in moving:
            bad |= tb.on_np[y]   # a support that is not at its home (and stays so)
    allowed = tb.fits_np[rows] & ~bad
    if later:
        for r, x in enumerate(rows):
            if x != twice and x != extra and x in later:
                allowed[r] &= ~later[x]
    for r, x in enumerate(rows):
        # only the mover that moves twice may end where it is now
        allowed[r, pos[x]] = x == twice and not bad[pos[x]] and tb.reach[pos[x]]
    if not allowed.any(axis=1).all():
        return None
    keep = allowed.any(axis=0)
    if keep.sum() < len(rows):
        return None
    cost = np.where(allowed[:, keep], tb.travel_np[keep], _BIG)
    ri, ci = linear_sum_assignment(cost)
    total = int(cost[ri, ci].sum())
    return None if total >= _BIG else total


def _one_more(tb: _Tables, pos: tuple[int, ...], occ: dict[int, int], movers: list[int],
              seen: set[int], later: dict[int, np.ndarray] | None = None) -> int | None:
    """The least put-down travel (with the extra move's own travel) of a plan with one
    move more than the blockers' one each, or ``None`` when there is none: one blocker
    moves twice (its first put-down, and the grasp there, at a place free of what does
    not move), one other object moves once, or (goal hold) the target moves first."""
    best: int | None = None

    def take(v: int | None, extra: int) -> None:
        nonlocal best
        if v is not None and (best is None or v + extra < best):
            best = v + extra

    free = ~_static(tb, pos, occ, set(movers), seen, False)

    def detour(x: int, free: np.ndarray = free) -> int | None:
        """Twice the travel to the nearest place ``x`` can be put down at for a while."""
        ok = tb.fits_np[x] & free
        ok[pos[x]] = False
        return 2 * int(tb.travel_np[ok].min()) if ok.any() else None

    for x in movers:
        d = detour(x)
        if d is not None and (best is None or d < best):
            take(_assign(tb, pos, occ, movers, seen, twice=x, later=later), d)
    if tb.hold:
        t = tb.targets[0]
        d = detour(t, ~_static(tb, pos, occ, set(movers), seen, True)) \
            if pos[t] != _GONE else None
        if d is not None:
            take(_assign(tb, pos, occ, movers, seen, target_moves=True,
                         later=_later(tb, pos, occ, seen, frozenset((t,)))), d)
    reach: np.ndarray = np.asarray(tb.fits_np[movers].any(axis=0))
    for z, loc in enumerate(pos):
        if loc == _GONE or z in seen or not tb.reach[loc]:
            continue
        frees = bool(reach[loc]) or bool((tb.conflict_np[loc] & reach).any())
        if not frees:
            continue
        take(_assign(tb, pos, occ, movers, seen, extra=z, later=later), tb.travel[loc])
    return best


def _successors(tb: _Tables, pos: tuple[int, ...]) -> list[tuple[Move, tuple[int, ...], int, int]]:
    """Every legal move from ``pos``: (move, next state, actions, travel)."""
    out: list[tuple[Move, tuple[int, ...], int, int]] = []
    if tb.hold and any(pos[t] == _GONE for t in tb.targets):
        return out
    occ = _occupied(pos)
    for x, src in enumerate(pos):
        if src == _GONE or not tb.reach[src]:
            continue
        if any(loc in occ for loc in tb.blocked_by[src]):
            continue
        if x in tb.targets:
            nxt = (*pos[:x], _GONE, *pos[x + 1:])
            out.append((("fetch", tb.ids[x], None), nxt, tb.per_target, tb.travel[src]))
        for d in tb.fits[x]:
            if d == src or d in occ:
                continue
            if any(occ.get(m, x) != x for m in tb.conflicting[d]):
                continue
            s = tb.support[d]
            if s != _GONE and pos[s] != tb.home[s]:
                continue
            nxt = (*pos[:x], d, *pos[x + 1:])
            out.append((("move", tb.ids[x], tb.keys[d]), nxt, 2,
                        tb.travel[src] + tb.travel[d]))
    return out


def _is_goal(tb: _Tables, pos: tuple[int, ...]) -> bool:
    if any(pos[t] != _GONE for t in tb.targets):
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


def _incumbent(tb: _Tables, budget: int, deadline: Deadline) -> tuple[Move, ...] | None:
    """A first plan, not necessarily optimal: best-first search on half the cost so far
    plus the matching bound (``budget`` expansions at most)."""
    return _best_first(tb, budget, deadline, False)


def _best_first(tb: _Tables, budget: int, deadline: Deadline,
                one_more: bool) -> tuple[Move, ...] | None:
    start = tuple(tb.home)
    parent: dict[tuple[int, ...], tuple[tuple[int, ...], Move] | None] = {start: None}
    g = {start: (0, 0)}
    h0 = _heuristic(tb, start, one_more=one_more)
    heap = [(h0[0], h0[1], 0, start)]
    counter = 0
    for _ in range(budget):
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
            hn = _heuristic(tb, nxt, one_more=one_more)
            counter += 1
            heapq.heappush(heap, ((ga + da) // 2 + hn[0], (gt + dt) // 2 + hn[1], counter, nxt))
    return None


def _cost(tb: _Tables, moves: tuple[Move, ...]) -> tuple[int, int]:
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
            pos[i] = _GONE
            actions += tb.per_target
    return actions, travel


def action_bound(problem: PlacementProblem) -> int:
    """The fewest actions any plan of ``problem`` can have, by the A* bound of the start
    (at least :meth:`PlacementProblem.lower_bound`; more when the blockers cannot all go
    straight to final places)."""
    tb = _Tables(problem)
    return _heuristic(tb, tuple(tb.home))[0]


def search_placement(problem: PlacementProblem, config: PlannerConfig | None = None,
                     deadline: Deadline | None = None,
                     first_budget: int = 300) -> SearchResult:
    """The optimal moves of ``problem`` (see the module doc). ``first_budget``: the
    expansions of the search for a first plan (an upper bound that prunes A*).

    When the time limit ends the search after a first plan, that plan comes back with
    ``proven=False`` and the bound A* had proven; otherwise raises
    :class:`PlanningTimeoutError`. Raises :class:`MemoryLimitError`, or
    :class:`HorizonLimitError` when no plan exists (within ``config.max_horizon``
    actions).
    """
    cfg = config or PlannerConfig()
    deadline = deadline or Deadline.start(cfg.time_limit_s)
    tb = _Tables(problem)
    target = problem.goal.targets[0]
    start = tuple(tb.home)
    h0 = _heuristic(tb, start)
    cap = cfg.max_horizon
    began = time.perf_counter()  # diagnostics only
    best = _incumbent(tb, first_budget, deadline)
    first_s = time.perf_counter() - began
    best_cost = None if best is None else _cost(tb, best)
    if best_cost is not None and cap is not None and best_cost[0] > cap:
        best, best_cost = None, None
    g: dict[tuple[int, ...], tuple[int, int]] = {start: (0, 0)}
    # the best bound known of each state; ``exact``: the full heuristic computed (a
    # state is pushed with the cheap bound and re-pushed when the full one is larger)
    h: dict[tuple[int, ...], tuple[int, int]] = {start: h0}
    exact: set[tuple[int, ...]] = {start}
    parent: dict[tuple[int, ...], tuple[tuple[int, ...], Move] | None] = {start: None}
    closed: set[tuple[int, ...]] = set()
    counter = 0
    heap: list[tuple[int, int, int, int, int, tuple[int, ...]]] = [
        (h0[0], h0[1], 0, 0, counter, start)]
    max_states = int(cfg.memory_limit_mb * 2**20 / _STATE_BYTES)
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
                                min(bound, best_cost), first_s)
        _fa, _ft, nga, ngt, _, pos = heapq.heappop(heap)
        ga, gt = -nga, -ngt
        if pos in closed or (ga, gt) != g[pos]:
            continue  # stale: reached more cheaply since
        if pos not in exact:
            exact.add(pos)
            full = _heuristic(tb, pos)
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
            if hn is None:
                hn = _cheap(tb, nxt)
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
