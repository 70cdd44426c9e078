"""The A* placement planner's admissible bound: a lower bound on the cost still to come.

For a table state (where every object is, ``-1`` for a fetched target) :func:`heuristic`
gives (actions, arm travel in mm) no way to the goal beats (``docs/planning.md``,
"Placement mode: the A* planner"):

- every object that transitively blocks a target still on the table (the *movers*, from
  the objects' current places) moves at least once and each remaining target is
  fetched: at least ``2 |movers| + per_target * targets`` actions; with ``restore``, each
  returning object away from home (or a mover) also goes back;
- a plan with exactly that many actions moves each mover exactly once and nothing else,
  so each goes to its final place: distinct places, none occupied by or overlapping an
  object that does not move, no support that moves away, (goal ``hold``) none in front
  of or on the target; and the places must admit an **order**: a mover goes after every
  mover that blocks it now, after every one whose place its final place keeps out (the
  same place, an overlap, in front of or on it), and after the object it is put on
  (which then must go home and stay). The least travel of such an assignment is a
  minimum-cost bipartite matching (``scipy.optimize.linear_sum_assignment``) when its
  order constraints have no cycle; a cycle is broken by branch and bound (each branch
  forbids one of the cycle's put-downs);
- when there is none, every plan needs one more move (2 actions), and such a plan has
  one of three shapes (a mover moves twice, one other object moves once, or, goal
  ``hold``, the target moves first): the least of their order-aware matchings with the
  extra move's own travel; if none exists, 4 more actions and each mover's nearest place.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from scipy.optimize import linear_sum_assignment

from pipeline.planning.placement import PlacementProblem
from pipeline.planning.plan import Goal

__all__ = ["GONE", "Tables", "blockers", "cheap_bound", "heuristic", "occupied", "within"]

GONE = -1             # a fetched target's place
_BIG = 10**12         # a forbidden pair of the matching
_MATCHINGS = 64       # matchings of one order-aware bound (then its least open bound)


class Tables:
    """The problem as arrays: objects ``0..n-1`` (``ids``), locations ``0..m-1``."""

    def __init__(self, problem: PlacementProblem) -> None:
        self.ids = tuple(problem.objects)
        oi = self.index = {x: i for i, x in enumerate(self.ids)}
        self.keys = tuple(problem.locations)
        li = self.loc_index = {k: i for i, k in enumerate(self.keys)}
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
        self.home_np = np.array(self.home, dtype=np.int64)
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


def occupied(pos: tuple[int, ...]) -> dict[int, int]:
    """Location -> the object standing there."""
    return {loc: i for i, loc in enumerate(pos) if loc != GONE}


def blockers(tb: Tables, pos: tuple[int, ...], occ: dict[int, int]) -> tuple[list[int], set[int]]:
    """The targets still on the table, and with them the objects blocking them
    (transitively, from the current places)."""
    left = [t for t in tb.targets if pos[t] != GONE]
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


def cheap_bound(tb: Tables, pos: tuple[int, ...]) -> tuple[int, int]:
    """The plain bound: each mover moved once to its nearest place (no matching)."""
    occ = occupied(pos)
    left, seen = blockers(tb, pos, occ)
    movers = seen - set(left)
    actions = 2 * len(movers) + tb.per_target * len(left)
    travel = (sum(tb.travel[pos[t]] for t in left)
              + sum(tb.travel[pos[x]] + tb.min_put[x] for x in movers))
    if tb.returning:
        a, t = _restore_extra(tb, pos, seen)
        return actions + a, travel + t
    return actions, travel


def _restore_extra(tb: Tables, pos: tuple[int, ...], seen: set[int]) -> tuple[int, int]:
    """With ``restore``: the moves (in actions) and travel still needed to bring the
    returning objects back, beyond the movers' first moves."""
    actions = travel = 0
    for x in sorted(tb.returning):
        if pos[x] == GONE:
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


@dataclass(slots=True)
class _State:
    """One state's facts shared by every matching of its bound."""

    pos: tuple[int, ...]
    occ: dict[int, int]
    seen: set[int]
    movers: list[int]
    posarr: np.ndarray
    at_home: np.ndarray
    present: np.ndarray
    seen_mask: np.ndarray
    _blocking: dict[int, list[int]] | None = None

    def blockers_of(self, tb: Tables, y: int) -> list[int]:
        """The objects that block ``y`` now (directly)."""
        if self._blocking is None:
            self._blocking = {}
        out = self._blocking.get(y)
        if out is None:
            out = [u for loc in tb.blocked_by[self.pos[y]]
                   if (u := self.occ.get(loc)) is not None and u != y]
            self._blocking[y] = out
        return out


def _state(tb: Tables, pos: tuple[int, ...], occ: dict[int, int], seen: set[int],
           movers: list[int]) -> _State:
    posarr = np.asarray(pos, dtype=np.int64)
    seen_mask = np.zeros(len(pos), dtype=bool)
    seen_mask[list(seen)] = True
    return _State(pos, occ, seen, movers, posarr, posarr == tb.home_np, posarr != GONE,
                  seen_mask)


def within(tb: Tables, pos: tuple[int, ...], actions: int) -> bool:
    """Whether :func:`heuristic`'s actions from ``pos`` are at most ``actions``,
    computing only what decides it (no travel: the matchings only as feasibility, the
    one-more shapes until the first that exists)."""
    if tb.returning:
        return cheap_bound(tb, pos)[0] <= actions
    occ = occupied(pos)
    left, seen = blockers(tb, pos, occ)
    movers = sorted(seen - set(left))
    slack = actions - 2 * len(movers) - tb.per_target * len(left)
    if slack < 0:
        return False
    if slack >= 4 or not movers:
        return True
    st = _state(tb, pos, occ, seen, movers)
    later = _later(tb, st)
    a = _allowed(tb, st, later=later)
    if a is not None and _ordered_match(tb, st, *a) is not None:
        return True
    if slack < 2:
        return False
    for _, _, make in _one_more_options(tb, st, later):
        a = make()
        if a is not None and _ordered_match(tb, st, *a) is not None:
            return True
    return False


def heuristic(tb: Tables, pos: tuple[int, ...], one_more: bool = True,
              cutoff: int | None = None) -> tuple[int, int]:
    """A lower bound on the (actions, travel) of any way from ``pos`` to the goal (the
    module doc). ``one_more=False``: no bound for plans with one extra move (2 more
    actions and the nearest places when the movers cannot all go straight home).
    ``cutoff``: when the actions exceed it, the travel may be a weaker bound (the
    one-more shapes are not searched for a state the caller prunes anyway)."""
    if tb.returning:
        return cheap_bound(tb, pos)
    occ = occupied(pos)
    left, seen = blockers(tb, pos, occ)
    movers = sorted(seen - set(left))
    actions = 2 * len(movers) + tb.per_target * len(left)
    base = (sum(tb.travel[pos[t]] for t in left)
            + sum(tb.travel[pos[x]] for x in movers))
    if not movers:
        return actions, base
    st = _state(tb, pos, occ, seen, movers)
    later = _later(tb, st)
    a = _allowed(tb, st, later=later)
    m0 = None if a is None else _ordered_match(tb, st, *a)
    if m0 is not None:
        return actions, base + m0
    if cutoff is not None and actions + 2 > cutoff:
        return actions + 2, base + sum(tb.min_put[x] for x in movers)
    one = _one_more(tb, st, later) if one_more else None
    if one is not None:
        return actions + 2, base + one
    return actions + (4 if one_more else 2), base + sum(tb.min_put[x] for x in movers)


def _later(tb: Tables, st: _State, skip: frozenset[int] = frozenset()) -> np.ndarray:
    """For each mover (a row, in ``st.movers``' order) that blocks objects of ``seen``
    (transitively, from the current places): the places its put-down must keep clear of,
    because each object it blocks is still standing where it is now when it moves (it
    can only be grasped after it): those places, what blocks them and what overlaps
    them. ``skip``: objects left out (a target that may move first)."""
    pos, seen = st.pos, st.seen
    nodes = sorted(seen - skip)
    at = {x: i for i, x in enumerate(nodes)}
    reach = np.zeros((len(nodes), len(nodes)), dtype=bool)  # reach[x, y]: x blocks y
    for y in nodes:
        for x in st.blockers_of(tb, y):
            if x in at and x != y:
                reach[at[x], at[y]] = True
    for k in range(len(nodes)):   # transitive closure (Warshall)
        reach |= reach[:, [k]] & reach[[k], :]
    np.fill_diagonal(reach, False)
    out = np.zeros((len(st.movers), len(tb.keys)), dtype=bool)
    rows = [at[x] for x in st.movers if x in at]
    if not rows or not reach.any():
        return out
    keep = tb.keepout_np[:, [pos[y] for y in nodes]]            # m x k
    hit = (reach[rows].astype(np.int32) @ keep.T.astype(np.int32)) > 0
    out[[r for r, x in enumerate(st.movers) if x in at]] = hit
    return out


def _static(tb: Tables, st: _State, moving: np.ndarray, target_moves: bool) -> np.ndarray:
    """The places no put-down may use while the objects outside ``moving`` (a mask)
    stay where they are (goal hold: the target too, unless it moves): occupied or
    overlapping."""
    stays = st.present & ~moving
    if not tb.hold or target_moves:
        stays &= ~st.seen_mask
    static = np.zeros(len(tb.keys), dtype=bool)
    static[st.posarr[stays]] = True
    return np.asarray(static | tb.conflict_np[:, static].any(axis=1))


_Allowed = tuple[list[int], np.ndarray, list[int]]


def _allowed(tb: Tables, st: _State, extra: int | None = None, twice: int | None = None,
             target_moves: bool = False,
             later: np.ndarray | None = None) -> _Allowed | None:
    """The rows (``movers`` and ``extra``, an object that does not block but moves
    once), where each may end (``None``: some row nowhere) when nothing else moves, and
    the objects that move once (the order constraints' nodes). ``later``
    (:func:`_later`): where each mover moved once must not go. ``twice``: the mover that
    moves twice (it may end where it is now, or hold up another mover put on it).
    ``target_moves`` (goal hold): the target moves once before it is fetched (it is not
    in the way, and nothing need keep clear of its place)."""
    pos = st.pos
    rows = list(st.movers) if extra is None else [*st.movers, extra]
    moving = np.zeros(len(pos), dtype=bool)
    moving[rows] = True
    bad = _static(tb, st, moving, target_moves)
    if tb.hold and not target_moves:
        for t in tb.targets:
            if pos[t] != GONE:
                bad[list(tb.blocked_by[pos[t]])] = True
    # a top (or any place) on an object that moves away for good, on a target (it
    # leaves, or is grasped last), on a support away from home (and staying so)
    sel = (moving & st.at_home) | (st.seen_mask & ~moving) | (st.present & ~st.at_home & ~moving)
    if twice is not None:
        sel[twice] = False
    if sel.any():
        bad |= tb.on_np[sel].any(axis=0)
    allowed = tb.fits_np[rows] & ~bad
    if later is not None:
        k = len(st.movers)
        r = -1 if twice is None else st.movers.index(twice)
        keep = allowed[r].copy()
        allowed[:k] &= ~later
        if r >= 0:
            allowed[r] = keep
    for r, x in enumerate(rows):
        # only the mover that moves twice may end where it is now
        allowed[r, pos[x]] = x == twice and not bad[pos[x]] and tb.reach[pos[x]]
    if not allowed.any(axis=1).all():
        return None
    single = [x for x in rows if x != twice]
    if not tb.hold:
        single += [t for t in tb.targets if pos[t] != GONE]
    return rows, allowed, single


def _floor(tb: Tables, allowed: np.ndarray) -> int:
    """A bound on the matching: each row's cheapest allowed place, shared or not."""
    return int(np.where(allowed, tb.travel_np, _BIG).min(axis=1).sum())


def _ordered_match(tb: Tables, st: _State, rows: list[int], allowed: np.ndarray,
                   single: list[int]) -> int | None:
    """The least travel of an assignment of ``rows`` to distinct ``allowed`` places that
    admits an order (the module doc; each object of ``single`` moves once). Branch and
    bound over the assignments of a cycle's put-downs (each branch forbids one), at most
    ``_MATCHINGS`` matchings; past that the least open bound (admissible)."""
    pos = st.pos
    index = {x: i for i, x in enumerate(single)}
    srcs = np.asarray([pos[x] for x in single], dtype=np.int64)
    # init[v]: u -> v, u blocks v now
    init = [[index[u] for u in st.blockers_of(tb, y) if u in index] for y in single]
    heap: list[tuple[int, int, frozenset[tuple[int, int]]]] = [(0, 0, frozenset())]
    tried: set[frozenset[tuple[int, int]]] = {frozenset()}
    count = 0
    while heap:
        low, _, ban = heapq.heappop(heap)
        if count >= _MATCHINGS:
            return low
        count += 1
        ok = allowed
        if ban:
            ok = allowed.copy()
            for r, d in ban:
                ok[r, d] = False
            if not ok.any(axis=1).all():
                continue
        cols = np.flatnonzero(ok.any(axis=0))
        if len(cols) < len(rows):
            continue
        cost = np.where(ok[:, cols], tb.travel_np[cols], _BIG)
        ri, ci = linear_sum_assignment(cost)
        total = int(cost[ri, ci].sum())
        if total >= _BIG:
            continue
        dest = {int(r): int(cols[c]) for r, c in zip(ri, ci, strict=True)}
        cycle = _cycle(tb, rows, dest, index, srcs, init)
        if cycle is None:
            return total
        for arc in cycle:
            child = ban | {arc}
            if child not in tried:
                tried.add(child)
                heapq.heappush(heap, (total, len(tried), child))
    return None


def _cycle(tb: Tables, rows: list[int], dest: dict[int, int], index: dict[int, int],
           srcs: np.ndarray, init: list[list[int]]) -> list[tuple[int, int]] | None:
    """The put-downs ``(row, place)`` on a cycle of the order constraints of
    :func:`_ordered_match` (``None``: they admit an order)."""
    n = len(srcs)
    preds: list[list[tuple[int, tuple[int, int] | None]]] = [
        [(u, None) for u in init[v]] for v in range(n)]
    row_of = {x: r for r, x in enumerate(rows)}
    for r, d in dest.items():
        v = index.get(rows[r])
        if v is None:
            continue
        y = tb.support[d]
        if y >= 0 and y in index and y in row_of:
            # on y, which moves once: y goes home first (and stays), then v on it
            ry = row_of[y]
            if dest[ry] != tb.home[y]:
                return [(r, d), (ry, dest[ry])]
            preds[v].append((index[y], (r, d)))
        for w in np.flatnonzero(tb.keepout_np[d, srcs]).tolist():
            if w != v:
                preds[v].append((w, (r, d)))
    colour = [0] * n   # 0 new, 1 on the path, 2 done
    for root in range(n):
        if colour[root]:
            continue
        stack: list[tuple[int, int]] = [(root, 0)]
        via: dict[int, tuple[int, tuple[int, int] | None]] = {}
        colour[root] = 1
        while stack:
            v, i = stack[-1]
            if i == len(preds[v]):
                colour[v] = 2
                stack.pop()
                continue
            stack[-1] = (v, i + 1)
            u, arc = preds[v][i]
            if colour[u] == 0:
                colour[u] = 1
                via[u] = (v, arc)
                stack.append((u, 0))
            elif colour[u] == 1:   # back to the path: u ... v -> u closes a cycle
                arcs = [arc]
                w = v
                while w != u:
                    w, a = via[w]
                    arcs.append(a)
                return [a for a in arcs if a is not None]
    return None


def _one_more_options(tb: Tables, st: _State, later: np.ndarray
                      ) -> list[tuple[int, int, Callable[[], _Allowed | None]]]:
    """The shapes of a plan with one move more than the movers' one each: (a floor of
    its travel beyond the movers' cheapest places, the extra move's least own travel,
    its rows and places, computed when called). One mover moves twice (its first
    put-down, and the grasp there, at a place free of what does not move), one other
    object moves once (after the movers that block it: nothing else moves), or (goal
    hold) the target moves first. Cheapest floor first."""
    pos, movers = st.pos, st.movers
    moving = np.zeros(len(pos), dtype=bool)
    moving[movers] = True
    free = ~_static(tb, st, moving, False)

    def detour(x: int, free: np.ndarray = free) -> int | None:
        """Twice the travel to the nearest place ``x`` can be put down at for a while."""
        ok = tb.fits_np[x] & free
        ok[pos[x]] = False
        return 2 * int(tb.travel_np[ok].min()) if ok.any() else None

    out: list[tuple[int, int, Callable[[], _Allowed | None]]] = []
    for x in movers:
        d = detour(x)
        if d is not None:
            out.append((d, d, partial(_allowed, tb, st, twice=x, later=later)))
    if tb.hold:
        t = tb.targets[0]
        if pos[t] != GONE:
            d = detour(t, ~_static(tb, st, moving, True))
            if d is not None:
                out.append((d, d, lambda: _allowed(tb, st, target_moves=True,
                                                   later=_later(tb, st, frozenset((t,))))))
    reach: np.ndarray = np.asarray(tb.fits_np[movers].any(axis=0))
    for z, loc in enumerate(pos):
        if loc == GONE or z in st.seen or not tb.reach[loc]:
            continue
        if not (reach[loc] or (tb.conflict_np[loc] & reach).any()):
            continue   # frees no place a mover could use
        if any(st.occ.get(b, -1) not in (-1, *movers) for b in tb.blocked_by[loc]):
            continue   # something that does not move blocks it
        out.append((tb.travel[loc] + tb.min_put[z], tb.travel[loc],
                    partial(_allowed, tb, st, extra=z, later=later)))
    out.sort(key=lambda o: o[0])
    return out


def _one_more(tb: Tables, st: _State, later: np.ndarray) -> int | None:
    """The least put-down travel (with the extra move's own travel) of a plan with one
    move more than the movers' one each (:func:`_one_more_options`), or ``None`` when
    there is none. Options are skipped once their floor (the movers' cheapest places,
    then :func:`_floor` of their allowed places, plus the extra travel) reaches the
    best value found."""
    base = sum(tb.min_put[x] for x in st.movers)
    best: int | None = None
    for low, extra, make in _one_more_options(tb, st, later):
        if best is not None and base + low >= best:
            break
        a = make()
        if a is None or (best is not None and _floor(tb, a[1]) + extra >= best):
            continue
        v = _ordered_match(tb, st, *a)
        if v is not None and (best is None or v + extra < best):
            best = v + extra
    return best
