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
  than once: at its detour on top (a surcharge in the matching: it covers one or two
  such movers);
- *an object outside them moves* (one or two): it is grasped where it stands and put
  down at a place it fits; the movers' final places are then only distinct and on no
  target, and the second extra move costs at least
  :func:`~.placement_tables.move_floor`.

The bound is the least of the shapes (``None``: none of them exists). Every relaxation
only drops constraints, so each is a lower bound on the plans of its shape.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from pipeline.planning.placement_order import _assign
from pipeline.planning.placement_tables import Tables, move_floor

if TYPE_CHECKING:
    from pipeline.planning.placement_bound import _State

__all__: list[str] = []

def _match(tb: Tables, allowed: list[int], dear: list[tuple[int, int]] | None = None
           ) -> int | None:
    """The least travel of an assignment of the rows to distinct places of ``allowed``
    (``None``: none; see :func:`~.placement_order._assign`)."""
    found = _assign(tb, allowed, dear)
    return None if found is None else found[0]


def _detour(tb: Tables, y: int, free: int) -> int | None:
    """Twice the travel to the nearest place ``y`` fits at within ``free`` (``None``:
    none): an extra move's put-down and the grasp there."""
    ok = tb.fits_mask[y] & free
    return 2 * tb.nearest(ok) if ok else None


def two_more(tb: Tables, st: _State, later: list[int]) -> int | None:
    """A lower bound on the put-down travel of a plan with exactly two moves more than
    the movers' one each, from the state ``st`` (the module doc); ``None``: no such
    plan."""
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
        m = _match(tb, plain, dear)
        if m is not None:
            keep(m + fixed + extras * low)

    if target is None:
        shape(base_ok, [*movers, *st.left], 0, 2)
    else:
        t = pos[target]
        clear = ~(left_taken | tb.blocked_mask[t])
        shape([a & clear for a in base_ok], movers, 0, 2)
        ct = det[target]
        if ct is not None:   # the target moves first (once or twice)
            shape(base_ok, [*movers, target], ct, 1)
    # shape 2: objects outside them move (one of them once or twice, or two once)
    _others(tb, st, later, keep, lambda: best, target)
    return best


def _others(tb: Tables, st: _State, later: list[int], keep: Callable[[int | None], None],
            best: Callable[[], int | None], target: int | None) -> None:
    """The shapes where objects outside the movers and the targets move (the module
    doc): ``keep`` gets each one's bound (``best``: the least so far; a shape whose
    floor reaches it is skipped). One such object ``z`` (once or twice): the
    movers' final places free of the objects that never move (not ``z``), the second
    extra move at least :func:`~.placement_tables.move_floor` (or a mover's own place at
    twice its nearest place on top). Two such objects, once each: nothing else moves
    more than once, and (goal ``hold``) the target stays where it is."""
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

    def one(gone: tuple[int, ...]) -> int | None:
        m = _match(tb, *rows(gone, -1))
        return None if m is None else m + floor

    def two(gone: tuple[int, ...]) -> int | None:
        a = rows(gone, clear)[0]
        return _match(tb, a) if all(a) else None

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
    floors = [one(every), two(every)]
    for cost, kind, gone in options:
        low = floors[kind]
        if low is None:
            continue
        bar = best()
        if bar is not None and low + cost >= bar:
            continue
        m = (one if kind == 0 else two)(gone)
        keep(None if m is None else m + cost)
