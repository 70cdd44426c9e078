"""The A* placement bound's travel for plans with two moves more than the movers' one each.

:func:`two_more` bounds the put-down travel (the movers' final places and the extra
moves' own travel, beyond the grasps of the movers and the fetches that every plan has)
of a plan with exactly two moves more than the movers' first ones (``docs/planning.md``,
"Placement mode: the A* planner", point 4). Such a plan has one of these shapes, each
bounded by a relaxation that keeps only what every plan of the shape must do:

- *no object outside the movers and the targets moves*: the movers' final places are
  distinct, free of every other object (and of what overlaps it), on no target and on
  no other object away from home (it never comes home); (goal ``hold``) while the target
  does not move, none where the target stands or in front of or on it. Each extra move is
  a put-down and a grasp at a place free of the objects that never move: twice the
  travel to the nearest such place of the object that moves (:func:`_detour`). A mover
  that moves once goes while what it blocks (transitively) still stands: not where that
  keeps it out (``later``); where it is now, or such a place, only when it moves more
  than once, and at most two movers do (:class:`_Matching`: the rows free to take
  those places). Goal ``hold``: one mover three times, or two movers twice each
  (:func:`_movers`: also the order-aware matching of :mod:`.placement_order`, one of the
  two as the mover that moves twice, the other ``loose``), or the target once or twice
  (:func:`_target`: with a mover that moves twice, order-aware too);
- *an object outside them moves* (one or two): it is grasped where it stands and put
  down at a place it fits; the movers' final places are then only distinct and on no
  target, and the second extra move costs at least
  :func:`~.placement_tables.move_floor` (one object ``z``: z's or a target's detour, or a
  mover's that moves twice, bounded also by the one-more shape's order-aware matching
  of z moving once and that mover twice); two objects once each: also the order-aware
  matching of the movers and the two.

The bound is the least of the shapes (``None``: none of them exists). Every relaxation
only drops constraints, so each is a lower bound on the plans of its shape; where two
lower bounds of one shape are known, the greater.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import combinations
from typing import TYPE_CHECKING

import numpy as np

from pipeline.planning.placement_order import _BIG, _assign, _assignment, _matrix
from pipeline.planning.placement_tables import Tables, _bits, move_floor

if TYPE_CHECKING:
    from pipeline.planning.placement_bound import _State

__all__: list[str] = []

def _match(tb: Tables, allowed: list[int], dear: list[tuple[int, int]] | None = None,
           most: int = 0) -> int | None:
    """The least travel of an assignment of the rows to distinct places of ``allowed``
    (``None``: none; see :func:`~.placement_order._assign`), at most ``most`` rows
    taking one of their ``dear`` places (a bit set per row and its surcharge): each such
    row is a mover that moves more than once, one of the ``most`` extra moves."""
    if dear is None or most == 0:
        found = _assign(tb, allowed)
        return None if found is None else found[0]
    union = 0
    for a, (d, _) in zip(allowed, dear, strict=True):
        union |= a | d
    cols = list(_bits(union))
    if len(cols) < len(allowed):
        return None
    ok = _matrix(allowed, tb.m)[:, cols]
    plain = np.where(ok, tb.travel_np[cols], _BIG)
    extra = np.where(_matrix([d for d, _ in dear], tb.m)[:, cols] & ~ok,
                     tb.travel_np[cols] + np.array([[c] for _, c in dear]), _BIG)
    both = np.minimum(plain, extra)
    solve = _assignment()
    ri, ci = solve(both)
    total = int(both[ri, ci].sum())
    if total >= _BIG:
        return None
    used = [int(r) for r, c in zip(ri, ci, strict=True) if plain[r, c] > both[r, c]]
    if len(used) <= most:   # the least of every number of dear rows: within ``most``
        return total
    rows = [r for r, (d, _) in enumerate(dear) if d]
    best: int | None = None
    # fewer dear rows never cost less than more (a subset's matchings are the superset's)
    for sub in combinations(rows, most):
        cost = plain.copy()
        cost[list(sub)] = both[list(sub)]
        ri, ci = solve(cost)
        v = int(cost[ri, ci].sum())
        if v < _BIG and (best is None or v < best):
            best = v
    return best


def _detour(tb: Tables, y: int, free: int) -> int | None:
    """Twice the travel to the nearest place ``y`` fits at within ``free`` (``None``:
    none): an extra move's put-down and the grasp there."""
    ok = tb.fits_mask[y] & free
    return 2 * tb.nearest(ok) if ok else None


def two_more(tb: Tables, st: _State, later: list[int], stop: int | None = None
             ) -> int | None:
    """A lower bound on the put-down travel of a plan with exactly two moves more than
    the movers' one each, from the state ``st`` (the module doc); ``None``: no such
    plan. ``stop``: once every shape left is at least ``stop``, the least of their
    floors (at least ``stop``) stands for them."""
    pos, movers = st.pos, st.movers
    prefix, _, _, left_taken, _, left_on, away_on = st.masks(tb)
    static = prefix[-1]                       # the other objects' places, overlaps
    free = ~static
    hold = tb.hold
    target = tb.targets[0] if hold and st.left else None
    best: int | None = None

    def keep(v: int | None) -> None:
        nonlocal best
        if v is not None and (best is None or v < best):
            best = v

    # shape 1: only movers and targets move (extra moves of theirs)
    det = {y: _detour(tb, y, free) for y in (*movers, *st.left)}
    base_ok = [tb.fits_mask[x] & free & ~left_on & ~away_on for x in movers]

    def shape(allowed: list[int], extra_by: list[int], fixed: int, extras: int) -> None:
        """The matching plus ``fixed`` and ``extras`` extra moves at the cheapest
        detour; a mover may take its own place at its detour less that cheapest one (it
        is one of the extra moves)."""
        costs = [c for y in extra_by if (c := det[y]) is not None]
        if not costs:
            return
        low = min(costs)
        plain, dear = [], []
        for r, (a, x) in enumerate(zip(allowed, movers, strict=True)):
            bit = 1 << pos[x]
            plain.append(a & ~bit & ~later[r])
            c = det[x]
            if c is None:   # it cannot move twice
                dear.append((0, 0))
                continue
            own = bit if tb.reach[pos[x]] and free & bit else 0
            dear.append(((a & ~bit & later[r]) | own, c - low))
        m = _match(tb, plain, dear, extras)
        if m is not None:
            keep(m + fixed + extras * low)

    if target is None:
        shape(base_ok, [*movers, *st.left], 0, 2)
    else:
        ct = det[target]
        if ct is not None:   # the target moves first (once or twice)
            _target(tb, st, later, base_ok, det, ct, keep, lambda: best, stop)
    # shape 2: objects outside them move (one of them once or twice, or two once)
    _others(tb, st, later, keep, lambda: best, target, stop)
    if target is not None:   # only movers move: one three times, or two twice each
        clear = ~(left_taken | tb.blocked_mask[pos[target]])
        _movers(tb, st, later, [a & clear for a in base_ok], det, keep, best, stop)
    return best


def _movers(tb: Tables, st: _State, later: list[int], allowed: list[int],
            det: dict[int, int | None], keep: Callable[[int | None], None],
            best: int | None, stop: int | None) -> None:
    """Goal hold, the target fetched where it stands and nothing but the movers moving
    (the module doc): one mover moves three times (each extra move at least its
    detour; its own place and the places ``later`` keeps out allowed), or two move
    twice each, bounded by the least of the relaxed matching (both movers' detours) and
    the order-aware one of :func:`~.placement_order._ordered_match` with either as the
    mover that moves twice and the other ``loose`` (its last move a node of the order,
    its first put-down twice the travel to its nearest place for a while). Candidates
    are tried cheapest floor first (the matching with every mover free to move twice)
    and skipped once their floor reaches ``best`` or ``stop``."""
    from pipeline.planning.placement_bound import _allowed, _wait_places
    from pipeline.planning.placement_order import _ordered_match

    movers = st.movers
    m = _twice_matching(tb, st, allowed, later, det)
    low = m.solve(range(len(movers)))
    if low is None:
        return
    cands: list[tuple[int, int, int]] = []   # (floor, row, row): a pair, or one row twice
    rows = [r for r, x in enumerate(movers) if det[x] is not None]
    for i, r in enumerate(rows):
        cands.append((low + 2 * (det[movers[r]] or 0), r, r))
        cands += [(low + (det[movers[r]] or 0) + (det[movers[q]] or 0), r, q)
                  for q in rows[i + 1:]]
    cands.sort()
    for floor, r, q in cands:
        cap = best if stop is None else stop if best is None else min(best, stop)
        if cap is not None and floor >= cap:
            keep(floor)
            return
        v = m.solve((r,) if r == q else (r, q))
        if v is None:
            continue
        x, y = movers[r], movers[q]
        v += (det[x] or 0) + (det[y] or 0)
        if r != q:
            for a, b in ((x, y), (y, x)):
                if cap is not None and v >= cap:
                    break
                got = _allowed(tb, st, twice=a, later=later, loose=b)
                wait = _wait_places(tb, st, b)
                if got is None or not wait:
                    v = None
                    break
                extra = 2 * tb.nearest(wait)
                o = _ordered_match(tb, st, *got, loose=frozenset((b,)),
                                   stop=None if cap is None else cap - extra)
                if o is None:
                    v = None
                    break
                v = max(v, o + extra)
        keep(v)
        if v is not None and (best is None or v < best):
            best = v


def _target(tb: Tables, st: _State, later: list[int], allowed: list[int],
            det: dict[int, int | None],
            ct: int, keep: Callable[[int | None], None], best: Callable[[], int | None],
            stop: int | None) -> None:
    """Goal hold, only the movers and the target moving, the target once before its
    fetch (at least ``ct``, its detour): twice (the movers once each), or once with a
    mover moving twice, bounded by the least of the relaxed matching (the mover's own
    place and the places ``later`` keeps out allowed, its detour) and the order-aware
    one of the one-more shape with that mover moving twice and the target moving.
    ``later`` holds here too: what a mover that moves once blocks, the target included,
    cannot move before it."""
    from pipeline.planning.placement_bound import _allowed
    from pipeline.planning.placement_order import _ordered_match

    movers = st.movers
    m = _twice_matching(tb, st, allowed, later, det)
    v0 = m.solve(())
    keep(None if v0 is None else v0 + 2 * ct)
    low = m.solve(range(len(movers)))
    if low is None:
        return
    for f, r in sorted((low + ct + c, r) for r, x in enumerate(movers)
                       if (c := det[x]) is not None):
        b = best()
        cap = b if stop is None else stop if b is None else min(b, stop)
        if cap is not None and f >= cap:
            keep(f)
            return
        v = m.solve((r,))
        if v is None:
            continue
        v += f - low
        if cap is None or v < cap:
            got = _allowed(tb, st, twice=movers[r], target_moves=True, later=later)
            o = None if got is None else _ordered_match(
                tb, st, *got, stop=None if cap is None else cap - ct)
            if o is None:
                continue
            v = max(v, o + ct)
        keep(v)


class _Matching:
    """Assignments of rows to distinct places, each row either at its ``plain`` places
    or (the rows of a chosen set) also at its ``dear`` ones, all at their travel."""

    def __init__(self, tb: Tables, plain: list[int], dear: list[int]) -> None:
        union = 0
        for a, d in zip(plain, dear, strict=True):
            union |= a | d
        self.cols = cols = list(_bits(union))
        self.n = len(plain)
        if len(cols) < self.n:
            return
        travel = tb.travel_np[cols]
        self.plain = np.where(_matrix(plain, tb.m)[:, cols], travel, _BIG)
        self.both = np.minimum(self.plain,
                               np.where(_matrix(dear, tb.m)[:, cols], travel, _BIG))

    def solve(self, rows: Iterable[int]) -> int | None:
        """The least travel with ``rows`` free to take their dear places (``None``:
        none)."""
        if len(self.cols) < self.n:
            return None
        cost = self.plain.copy()
        sub = list(rows)
        cost[sub] = self.both[sub]
        ri, ci = _assignment()(cost)
        total = int(cost[ri, ci].sum())
        return None if total >= _BIG else total


def _others(tb: Tables, st: _State, later: list[int], keep: Callable[[int | None], None],
            best: Callable[[], int | None], target: int | None,
            stop: int | None = None) -> None:
    """The shapes where objects outside the movers and the targets move (the module
    doc): ``keep`` gets each one's bound (``best``: the least so far; a shape whose
    floor reaches it is skipped). One such object ``z`` (once or twice): the
    movers' final places free of the objects that never move (not ``z``), the second
    extra move at least :func:`~.placement_tables.move_floor` (or a mover's own place at
    twice its nearest place on top). Two such objects, once each: nothing else moves
    more than once, and (goal ``hold``) the target stays where it is."""
    from pipeline.planning.placement_bound import _allowed
    from pipeline.planning.placement_order import _ordered_match

    pos, movers = st.pos, st.movers
    _, _, _, left_taken, _, left_on, _ = st.masks(tb)
    taken = {z: (1 << pos[z]) | tb.conflict_col[pos[z]] for z in st.others}
    away = {z: tb.on_mask[z] for z in st.others if not st.at_home[z]}
    first = {z: tb.travel[pos[z]] + tb.min_put[z] for z in st.others
             if tb.reach[pos[z]] and tb.fits[z]}
    if not first:
        return
    fits_union = 0
    for x in movers:
        fits_union |= tb.fits_mask[x]
    # the objects whose move can free a place a mover fits at
    useful = [z for z in first if (taken[z] | away.get(z, 0)) & fits_union]
    idle = sorted((c, z) for z, c in first.items() if z not in useful)
    clear = -1 if target is None else ~(left_taken | tb.blocked_mask[pos[target]])
    floor = move_floor(tb, pos)

    def allowed(gone: tuple[int, ...], cl: int) -> list[int]:
        bad = left_on
        for z, t in taken.items():
            if z not in gone:
                bad |= t
        for z, t in away.items():
            if z not in gone:
                bad |= t
        return [tb.fits_mask[x] & ~bad & cl for x in movers]

    def rows(gone: tuple[int, ...], cl: int) -> tuple[list[int], list[tuple[int, int]]]:
        """Each mover's places when it moves once (not where what it blocks stands when
        it moves), and at a surcharge, when it moves twice (the second extra move)."""
        plain, dear = [], []
        for r, (a, x) in enumerate(zip(allowed(gone, cl), movers, strict=True)):
            bit = 1 << pos[x]
            plain.append(a & ~bit & ~later[r])
            own = bit if tb.reach[pos[x]] else 0
            dear.append(((a & ~bit & later[r]) | own, 2 * tb.min_put[x] - floor))
        return plain, dear

    def one(gone: tuple[int, ...], cap: int | None = None, exact: bool = True
            ) -> int | None:
        """No mover moves twice (the second extra move at least ``floor``; with one
        object ``z`` gone, one of z's or a target's, twice its nearest place), or one does
        (twice its nearest place; with one object ``z`` gone, goal hold, none when
        something outside the movers and the target blocks z, only the target's move when
        the target does, else also the order-aware matching of ``z`` moving once and that mover
        twice, less ``z``'s nearest place, which the caller adds). ``cap``: once every
        value left is at least ``cap``, the least of their floors. ``exact=False``: the
        relaxed shapes only (a floor of every option with fewer objects gone)."""
        plain, dear = rows(gone, -1)
        m = _Matching(tb, plain, [d for d, _ in dear])
        v0 = m.solve(())
        z = gone[0] if len(gone) == 1 and exact else None
        second = floor
        if z is not None:   # z again, or a target (the others: shapes of two objects)
            second = 2 * min(tb.min_put[y] for y in (z, *st.left))
        out = None if v0 is None else v0 + second
        low = m.solve(range(len(plain)))
        if low is None:
            return out
        if z is not None and tb.hold:
            by = {st.occ.get(b, -1) for b in tb.blocked_by[pos[z]]} - {-1, *movers}
            if by - set(st.left):
                return None   # what blocks z never moves: it cannot move either
            if by:   # the target blocks z: it moves (the second extra move), nothing else
                return None if v0 is None else v0 + 2 * min(tb.min_put[y] for y in st.left)
        for f, r in sorted((low + 2 * tb.min_put[x], r) for r, x in enumerate(movers)):
            lim = out if cap is None else cap if out is None else min(out, cap)
            if lim is not None and f >= lim:
                return f if out is None else min(out, f)
            v = m.solve((r,))
            if v is None:
                continue
            v += 2 * tb.min_put[movers[r]]
            if z is not None and (lim is None or v < lim):
                got = _allowed(tb, st, extra=z, twice=movers[r], later=later)
                o = None if got is None else _ordered_match(
                    tb, st, *got, stop=None if lim is None else lim + tb.min_put[z])
                if o is None:
                    continue
                v = max(v, o - tb.min_put[z])
            if out is None or v < out:
                out = v
        return out

    def two(gone: tuple[int, ...], cap: int | None = None, exact: bool = True
            ) -> int | None:
        """Two objects once each, the target where it stands: the plain matching; with
        both known and blocked by nothing but the movers and each other, also the
        order-aware matching of the movers and the two (less their nearest places,
        which the caller adds). ``cap``: no refinement once the plain one reaches it."""
        a = rows(gone, clear)[0]
        v = _match(tb, a) if all(a) else None
        if v is None or len(gone) != 2 or not exact or (cap is not None and v >= cap):
            return v
        ok = (*movers, *gone, *(() if tb.hold else st.left))
        if any(st.occ.get(b, -1) not in (-1, *ok) for z in gone
               for b in tb.blocked_by[pos[z]]):
            return None   # what blocks one of them never moves (goal hold: the target)
        got = _allowed(tb, st, extra=gone[0], extra2=gone[1], later=later)
        near = tb.min_put[gone[0]] + tb.min_put[gone[1]]
        o = None if got is None else _ordered_match(
            tb, st, *got, stop=None if cap is None else cap + near)
        return None if o is None else max(v, o - near)

    # (the extra moves' own travel, which shape, the objects that leave their places);
    # with every useful object gone, the least matching of each shape, a floor for all
    options: list[tuple[int, int, tuple[int, ...]]] = [(first[z], 0, (z,)) for z in useful]
    if idle:
        options.append((idle[0][0], 0, ()))
        options += [(first[z] + idle[0][0], 1, (z,)) for z in useful]
    if len(idle) >= 2:
        options.append((idle[0][0] + idle[1][0], 1, ()))
    options += [(first[z1] + first[z2], 1, (z1, z2))
                for i, z1 in enumerate(useful) for z2 in useful[i + 1:]]
    options.sort()
    every = tuple(useful)
    floors = [one(every, None, False), two(every, None, False)]
    for cost, kind, gone in options:
        low = floors[kind]
        if low is None:
            continue
        bar = best()
        lim = bar if stop is None else stop if bar is None else min(bar, stop)
        if lim is not None and low + cost >= lim:
            keep(low + cost)
            continue
        m = (one if kind == 0 else two)(gone, None if lim is None else lim - cost)
        keep(None if m is None else m + cost)


def _twice_matching(tb: Tables, st: _State, allowed: list[int], later: list[int],
                    det: dict[int, int | None]) -> _Matching:
    """The matching of the movers' final places where each may also move twice: once,
    not where its own place or what ``later`` keeps out; twice (a row's dear places,
    when it has a detour ``det``), its own place too and those ``later`` keeps out."""
    pos = st.pos
    plain, dear = [], []
    for r, (a, x) in enumerate(zip(allowed, st.movers, strict=True)):
        bit = 1 << pos[x]
        plain.append(a & ~bit & ~later[r])
        own = a & bit if tb.reach[pos[x]] else 0
        dear.append((a & ~bit & later[r]) | own if det[x] is not None else 0)
    return _Matching(tb, plain, dear)
