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
  extra move's own travel (the mover that moves twice is two moves in the order, its
  first put-down a row of the matching of its own: :mod:`.placement_order`); if none
  exists, 4 more actions and each mover's nearest place;
- every move beyond the movers' first ones costs at least the least move's travel
  (:func:`~.placement_tables.move_floor`), for ways with more actions than the shapes;
  with exactly two moves more than the movers', at least the relaxed shapes of
  :mod:`.placement_two` (only movers and the target move, or one or two others).

Sets of locations and of objects are Python integers used as bit sets (a state has some
40 objects and 100 locations: numpy's per-call overhead dominated on arrays that small);
only the matchings themselves build numpy matrices (the tables: :mod:`.placement_tables`).
:class:`BoundCache` keeps what a
state's bound decided, keyed by the state, for the searches that meet it again.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

from pipeline.planning.placement_order import _ordered_match
from pipeline.planning.placement_tables import (
    GONE,
    Tables,
    blockers,
    cheap_bound,
    move_floor,
    occupied,
)
from pipeline.planning.placement_two import two_more

__all__ = ["GONE", "BoundCache", "Tables", "blockers", "cheap_bound", "heuristic",
           "occupied", "within"]



@dataclass(slots=True)
class _State:
    """One state's facts shared by every matching of its bound."""

    pos: tuple[int, ...]
    occ: dict[int, int]
    seen: set[int]
    movers: list[int]
    at_home: list[bool]         # per object
    others: list[int]           # the objects on the table outside ``seen``
    left: list[int]             # the targets on the table
    _blocking: dict[int, list[int]] = field(default_factory=dict)
    # per mover: the places (with what overlaps them) of the objects it blocks now,
    # transitively; they stand there until it first moves (set by :func:`_later`)
    held: dict[int, int] | None = None
    _masks: tuple[list[int], list[int], dict[int, int], int, int, int, int] | None = None

    def blockers_of(self, tb: Tables, y: int) -> list[int]:
        """The objects that block ``y`` now (directly)."""
        out = self._blocking.get(y)
        if out is None:
            out = [u for loc in tb.blocked_by[self.pos[y]]
                   if (u := self.occ.get(loc)) is not None and u != y]
            self._blocking[y] = out
        return out

    def masks(self, tb: Tables) -> tuple[list[int], list[int], dict[int, int], int, int,
                                         int, int]:
        """The places taken by ``others`` (each place with what overlaps it) as prefix
        and suffix unions (so that one of them can be left out) and the index of each;
        the places taken by the targets left; the places on the movers at home, on the
        targets left, on the others away from home."""
        if self._masks is None:
            pos = self.pos
            taken = [(1 << pos[x]) | tb.conflict_col[pos[x]] for x in self.others]
            prefix = [0]
            for t in taken:
                prefix.append(prefix[-1] | t)
            suffix = [0]
            for t in reversed(taken):
                suffix.append(suffix[-1] | t)
            suffix.reverse()
            left_taken = movers_on = left_on = away_on = 0
            for t in self.left:
                left_taken |= (1 << pos[t]) | tb.conflict_col[pos[t]]
                left_on |= tb.on_mask[t]
            for x in self.movers:
                if self.at_home[x]:
                    movers_on |= tb.on_mask[x]
            for x in self.others:
                if not self.at_home[x]:
                    away_on |= tb.on_mask[x]
            self._masks = (prefix, suffix, {x: i for i, x in enumerate(self.others)},
                           left_taken, movers_on, left_on, away_on)
        return self._masks


def _state(tb: Tables, pos: tuple[int, ...], occ: dict[int, int], seen: set[int],
           movers: list[int]) -> _State:
    return _State(pos, occ, seen, movers,
                  [p == h for p, h in zip(pos, tb.home, strict=True)],
                  [x for x, p in enumerate(pos) if p != GONE and x not in seen],
                  [t for t in tb.targets if pos[t] != GONE])


def _decide(tb: Tables, pos: tuple[int, ...], actions: int,
            cache: BoundCache | None) -> bool:
    """:func:`within`, recording in ``cache`` what it found out about ``pos``."""
    if tb.returning:
        return cheap_bound(tb, pos)[0] <= actions
    known = None if cache is None else cache.levels.get(pos)
    if known is not None:
        if known[1] <= actions:
            return True
        if known[0] > actions:
            return False
    occ = occupied(pos)
    left, seen = blockers(tb, pos, occ)
    movers = sorted(seen - set(left))
    base = 2 * len(movers) + tb.per_target * len(left)
    slack = actions - base
    if slack < 0:
        return False
    if slack >= 4 or not movers:
        return True
    st = _state(tb, pos, occ, seen, movers)
    later = _later(tb, st)
    if known is None or known[0] == base:   # else: no plan of the base's actions
        a = _allowed(tb, st, later=later)
        if a is not None and _ordered_match(tb, st, *a, least=False) is not None:
            _learn(cache, pos, base, base)
            return True
    if slack < 2:
        _learn(cache, pos, base + 2, base + 4)
        return False
    for _, _, make in _one_more_options(tb, st, later):
        a = make()
        if a is not None and _ordered_match(tb, st, *a, least=False) is not None:
            _learn(cache, pos, base + 2, base + 2)
            return True
    _learn(cache, pos, base + 4, base + 4)
    return False


def _learn(cache: BoundCache | None, pos: tuple[int, ...], lo: int, hi: int) -> None:
    if cache is not None:
        cache.levels[pos] = (lo, hi)


@dataclass(slots=True)
class BoundCache:
    """What the bound found out about states, keyed by the state (the position tuple):
    ``levels[pos]``: the least and the greatest value the bound's actions may still have
    (equal once decided). Valid for one problem's :class:`Tables`."""

    levels: dict[tuple[int, ...], tuple[int, int]] = field(default_factory=dict)

    def within(self, tb: Tables, pos: tuple[int, ...], actions: int) -> bool:
        """:func:`within`, computing only what this cache does not decide."""
        return _decide(tb, pos, actions, self)


def within(tb: Tables, pos: tuple[int, ...], actions: int) -> bool:
    """Whether :func:`heuristic`'s actions from ``pos`` are at most ``actions``,
    computing only what decides it (no travel: the matchings only as feasibility, the
    one-more shapes until the first that exists)."""
    return _decide(tb, pos, actions, None)


def heuristic(tb: Tables, pos: tuple[int, ...], one_more: bool = True,
              cutoff: int | None = None, ordered: bool = True,
              travel_cutoff: int | None = None, at_least: int | None = None
              ) -> tuple[int, int]:
    """A lower bound on the (actions, travel) of any way from ``pos`` to the goal (the
    module doc). ``one_more=False``: no bound for plans with one extra move (2 more
    actions and the nearest places when the movers cannot all go straight home).
    ``cutoff``: when the actions exceed it, the travel may be a weaker bound (the
    one-more shapes are not searched for a state the caller prunes anyway).
    ``ordered=False``: the movers' matching without its order constraints (weaker, still
    a lower bound; a cheap guide). ``travel_cutoff`` (with ``cutoff``): when the actions
    equal ``cutoff`` and the travel is at least ``travel_cutoff``, the travel may be any
    lower bound of at least ``travel_cutoff`` (the actions too, a lower one: the caller
    prunes such a state anyway). ``at_least``: no way from ``pos`` has fewer actions
    (known otherwise, e.g. the fewest actions of a plan, proven, minus those so far):
    the bound is then on the ways with at least that many (with more than the movers'
    one move each: the one-more shapes, without the plain matching)."""
    if tb.returning:
        ra, rt = cheap_bound(tb, pos)   # its travel holds for any number of actions
        return (ra if at_least is None else max(ra, at_least)), rt
    occ = occupied(pos)
    left, seen = blockers(tb, pos, occ)
    movers = sorted(seen - set(left))
    actions = 2 * len(movers) + tb.per_target * len(left)
    base = (sum(tb.travel[pos[t]] for t in left)
            + sum(tb.travel[pos[x]] for x in movers))
    floor = base + sum(tb.min_put[x] for x in movers)   # any way's travel, at least

    def beyond(total: int) -> int:
        """The floor of a way with ``total`` actions: each move beyond the movers'
        first ones costs at least :func:`~.placement_tables.move_floor`."""
        return floor + (total - actions + 1) // 2 * move_floor(tb, pos)

    def two(total: int, st: _State | None = None, later: list[int] | None = None
            ) -> tuple[int, int]:
        """``total`` actions, with the travel of plans with two moves more than the
        movers' (:func:`~.placement_two.two_more`) when ``total`` is that many."""
        low = beyond(total)
        if total != actions + 4 or not movers or not one_more:
            return total, low
        st = st or _state(tb, pos, occ, seen, movers)
        stop = None
        if cutoff is not None and travel_cutoff is not None and total == cutoff:
            stop = travel_cutoff - base
        v = two_more(tb, st, _later(tb, st) if later is None else later, stop)
        return total, low if v is None else max(low, base + v)

    if at_least is not None and at_least > actions + (2 if one_more else 0):
        return two(at_least)   # more than one move more
    if not movers:
        total = actions if at_least is None else max(actions, at_least)
        return total, beyond(total)
    st = _state(tb, pos, occ, seen, movers)
    later = _later(tb, st)
    if at_least is None or at_least <= actions:
        a = _allowed(tb, st, later=later)
        stop = None
        if cutoff is not None and travel_cutoff is not None and actions == cutoff:
            stop = travel_cutoff - base
        m0 = None if a is None else _ordered_match(tb, st, *a, ordered=ordered, stop=stop)
        if m0 is not None:
            return actions, base + m0
    if cutoff is not None and actions + 2 > cutoff:
        return actions + 2, beyond(actions + 2)
    stop = None
    if cutoff is not None and travel_cutoff is not None and actions + 2 == cutoff:
        stop = travel_cutoff - base
    one = _one_more(tb, st, later, stop) if one_more else None
    if one is not None:
        return actions + 2, base + one
    more = actions + (4 if one_more else 2)
    more = more if at_least is None else max(more, at_least)
    return two(more, st, later)


def _later(tb: Tables, st: _State, skip: frozenset[int] = frozenset()) -> list[int]:
    """For each mover (in ``st.movers``' order) that blocks objects of ``seen``
    (transitively, from the current places): the places (a bit set) its put-down must
    keep clear of, because each object it blocks is still standing where it is now when
    it moves (it can only be grasped after it): those places, what blocks them and what
    overlaps them. ``skip``: objects left out (a target that may move first)."""
    pos = st.pos
    nodes = st.seen - skip
    succ: dict[int, list[int]] = {x: [] for x in nodes}   # x blocks y
    for y in sorted(nodes):
        for x in st.blockers_of(tb, y):
            if x in nodes and x != y:
                succ[x].append(y)
    out: list[int] = []
    held: dict[int, int] | None = {} if not skip and st.held is None else None
    if held is not None:
        st.held = held
    for x in st.movers:
        if x not in nodes:
            out.append(0)
            continue
        hit = taken = 0
        done = {x}
        todo = list(succ[x])
        while todo:
            y = todo.pop()
            if y in done:
                continue
            done.add(y)
            hit |= tb.keepout_col[pos[y]]
            taken |= (1 << pos[y]) | tb.conflict_col[pos[y]]
            todo.extend(succ[y])
        out.append(hit)
        if held is not None:
            held[x] = taken
    return out


def _static(tb: Tables, st: _State, extra: int | None, target_moves: bool,
            extra2: int | None = None) -> int:
    """The places (a bit set) no put-down may use while the objects other than the
    movers, ``extra`` and ``extra2`` stay where they are (goal hold: the target too,
    unless it moves): occupied or overlapping."""
    prefix, suffix, at, left_taken, *_ = st.masks(tb)
    if extra2 is not None:   # two left out: the union of the others, one by one
        out = 0
        for x in st.others:
            if x != extra and x != extra2:
                out |= (1 << st.pos[x]) | tb.conflict_col[st.pos[x]]
    elif extra is None:
        out = prefix[-1]
    else:
        i = at[extra]
        out = prefix[i] | suffix[i + 1]
    if tb.hold and not target_moves:
        out |= left_taken
    return out


# rows, their places, the objects that move once, the first places of the mover that
# moves twice (0: none moves twice)
_Allowed = tuple[list[int], list[int], list[int], int]


def _allowed(tb: Tables, st: _State, extra: int | None = None, twice: int | None = None,
             target_moves: bool = False, later: list[int] | None = None,
             loose: int | None = None, extra2: int | None = None) -> _Allowed | None:
    """The rows (``movers`` and ``extra``, an object that does not block but moves
    once), where each may end (a bit set per row; ``None``: some row nowhere) when
    nothing else moves, and the objects that move once (the order constraints' nodes).
    ``later`` (:func:`_later`): where each mover moved once must not go. ``twice``: the
    mover that moves twice (it may end where it is now, or hold up another mover put on
    it). ``target_moves`` (goal hold): the target moves once before it is fetched (it is
    not in the way, and nothing need keep clear of its place). ``loose``: a second mover
    that moves twice (like ``twice``, but a node of the order for its last move only:
    :func:`~.placement_order._ordered_match`; its first put-down is not a row).
    ``extra2``: a second object like ``extra``."""
    pos = st.pos
    extras = [x for x in (extra, extra2) if x is not None]
    rows = [*st.movers, *extras]
    bad = _static(tb, st, extra, target_moves, extra2)
    if tb.hold and not target_moves:
        for t in st.left:
            bad |= tb.blocked_mask[pos[t]]
    # a top (or any place) on an object that moves away for good, on a target (it
    # leaves, or is grasped last), on a support away from home (and staying so)
    *_, movers_on, left_on, away_on = st.masks(tb)
    at_home = st.at_home
    if (twice is not None and at_home[twice]) or (loose is not None and at_home[loose]):
        movers_on = 0
        for x in st.movers:
            if at_home[x] and x != twice and x != loose:
                movers_on |= tb.on_mask[x]
    if any(not at_home[x] for x in extras):
        away_on = 0
        for x in st.others:
            if not at_home[x] and x not in extras:
                away_on |= tb.on_mask[x]
    bad |= movers_on | left_on | away_on
    for x in extras:
        if at_home[x]:
            bad |= tb.on_mask[x]
    allowed = [tb.fits_mask[x] & ~bad for x in rows]
    if later is not None:
        for r, x in enumerate(st.movers):
            if x != twice and x != loose:
                allowed[r] &= ~later[r]
    for r, x in enumerate(rows):
        # only the mover that moves twice may end where it is now
        bit = 1 << pos[x]
        if x in (twice, loose) and not bad & bit and tb.reach[pos[x]]:
            allowed[r] |= bit
        else:
            allowed[r] &= ~bit
        if not allowed[r]:
            return None
    single = [x for x in rows if x != twice]
    if not tb.hold:
        single += [t for t in tb.targets if pos[t] != GONE]
    stay = 0
    if twice is not None:
        stay = _wait_places(tb, st, twice, away_on, extra, target_moves)
        if not stay:
            return None
    return rows, allowed, single, stay


def _wait_places(tb: Tables, st: _State, x: int, away_on: int | None = None,
                 gone: int | None = None, target_moves: bool = False) -> int:
    """The places (a bit set) where the mover ``x`` can be put down first when it moves
    twice and nothing but the movers moves (goal hold: the target fetched where it
    stands): a free place, not where what it blocks stands (it moves first), nor where
    it is, nor on what stays away from home (``away_on``: those tops, from
    :meth:`_State.masks` if not given). ``gone``: an object outside the movers that
    moves once too (its place may be free by then); ``target_moves`` (goal hold): the
    target moves once before its fetch (likewise)."""
    pos = st.pos
    if away_on is None:
        away_on = st.masks(tb)[6]
    stay = (tb.fits_mask[x] & ~_static(tb, st, gone, target_moves) & ~(1 << pos[x])
            & ~(st.held or {}).get(x, 0) & ~away_on)
    # nor where what never moves (goal hold: the target too) would block it there
    for o in (*st.others, *(st.left if tb.hold and not target_moves else ())):
        if o != gone:
            stay &= ~tb.keepout_row[pos[o]]
    return stay


def _floor(tb: Tables, allowed: list[int]) -> int:
    """A bound on the matching: each row's cheapest allowed place, shared or not."""
    return sum(tb.nearest(a) for a in allowed)



def _one_more_options(tb: Tables, st: _State, later: list[int]
                      ) -> list[tuple[int, int, Callable[[], _Allowed | None]]]:
    """The shapes of a plan with one move more than the movers' one each: (a floor of
    its travel beyond the movers' cheapest places, the extra move's least own travel
    not in the matching, its rows and places, computed when called). One mover moves
    twice (its first put-down, and the grasp there, a row of the matching: 0 here; the
    floor: the nearest place free of what does not move and of what it blocks), one other
    object moves once (after the movers that block it: nothing else moves), or (goal
    hold) the target moves first. Cheapest floor first."""
    pos, movers = st.pos, st.movers
    free = ~_static(tb, st, None, False)

    def detour(x: int, free: int = free) -> int | None:
        """Twice the travel to the nearest place ``x`` can be put down at for a while."""
        ok = tb.fits_mask[x] & free & ~(1 << pos[x])
        return 2 * tb.nearest(ok) if ok else None

    out: list[tuple[int, int, Callable[[], _Allowed | None]]] = []
    held = st.held or {}
    for x in movers:
        # its first put-down comes before the objects it blocks move: not where they are
        d = detour(x, free & ~held.get(x, 0))
        if d is not None:
            out.append((d, 0, partial(_allowed, tb, st, twice=x, later=later)))
    if tb.hold:
        t = tb.targets[0]
        if pos[t] != GONE:
            d = detour(t, ~_static(tb, st, None, True))
            if d is not None:
                out.append((d, d, lambda: _allowed(tb, st, target_moves=True,
                                                   later=_later(tb, st, frozenset((t,))))))
    reach = 0
    for x in movers:
        reach |= tb.fits_mask[x]
    # what may block an object that moves once: movers, and (goal give) the targets,
    # which leave when handed over (goal hold: the target is grasped last)
    stay = (-1, *movers, *(() if tb.hold else st.left))
    for z, loc in enumerate(pos):
        if loc == GONE or z in st.seen or not tb.reach[loc]:
            continue
        if not (reach >> loc & 1 or tb.conflict_row[loc] & reach):
            continue   # frees no place a mover could use
        if any(st.occ.get(b, -1) not in stay for b in tb.blocked_by[loc]):
            continue   # something that does not move blocks it
        out.append((tb.travel[loc] + tb.min_put[z], tb.travel[loc],
                    partial(_allowed, tb, st, extra=z, later=later)))
    out.sort(key=lambda o: o[0])
    return out


def _one_more(tb: Tables, st: _State, later: list[int], stop: int | None = None
              ) -> int | None:
    """The least put-down travel (with the extra move's own travel) of a plan with one
    move more than the movers' one each (:func:`_one_more_options`), or ``None`` when
    there is none. Options are skipped once their floor (the movers' cheapest places,
    then :func:`_floor` of their allowed places, plus the extra travel) reaches the
    best value found. ``stop``: once every value left is at least ``stop``, the least
    of their lower bounds (at least ``stop``) stands for them (the caller prunes such a
    state anyway; with none left to exist, still a lower bound on a plan's cost)."""
    base = sum(tb.min_put[x] for x in st.movers)
    best: int | None = None   # the least lower bound of the options so far

    def lim() -> int | None:
        return stop if best is None else best if stop is None else min(best, stop)

    for low, extra, make in _one_more_options(tb, st, later):
        cap = lim()
        if cap is not None and base + low >= cap:
            if best is None or base + low < best:
                best = base + low
            break
        a = make()
        if a is None:
            continue
        floor = _floor(tb, a[1]) + extra + (2 * tb.nearest(a[3]) if a[3] else 0)
        if cap is not None and floor >= cap:
            if best is None or floor < best:
                best = floor
            continue
        v = _ordered_match(tb, st, *a, stop=None if cap is None else cap - extra)
        if v is not None and (best is None or v + extra < best):
            best = v + extra
    return best
