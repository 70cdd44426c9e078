"""The A* placement planner's problem as bit sets, and the plain bound.

:class:`Tables` holds a :class:`~pipeline.planning.placement.PlacementProblem` as Python
integers used as bit sets (a state has some 40 objects and 100 locations: numpy's
per-call overhead dominated on arrays that small); :func:`blockers` the objects that
still block a target, :func:`cheap_bound` the plain bound (each mover moved once to its
nearest place). The order-aware bound built on them is :mod:`.placement_bound`.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import numpy as np

from pipeline.planning.placement import PlacementProblem
from pipeline.planning.plan import Goal

__all__ = ["GONE", "Tables", "blockers", "cheap_bound", "move_floor", "occupied"]

GONE = -1             # a fetched target's place


def _mask(items: Iterable[int]) -> int:
    out = 0
    for i in items:
        out |= 1 << i
    return out


def _bits(mask: int) -> Iterator[int]:
    """The members of a bit set, ascending."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


class Tables:
    """The problem as arrays: objects ``0..n-1`` (``ids``), locations ``0..m-1``; sets
    of locations as bit sets (``*_mask``, ``*_row``, ``*_col``)."""

    def __init__(self, problem: PlacementProblem) -> None:
        self.ids = tuple(problem.objects)
        oi = self.index = {x: i for i, x in enumerate(self.ids)}
        self.keys = tuple(problem.locations)
        li = self.loc_index = {k: i for i, k in enumerate(self.keys)}
        m = self.m = len(self.keys)
        locs = [problem.locations[k] for k in self.keys]
        self.travel = [lc.travel_mm for lc in locs]
        self.travel_np = np.array(self.travel, dtype=np.int64)
        self.reach = [lc.reachable for lc in locs]
        self.blocked_by = [tuple(li[a] for a in problem.blocked_by.get(k, ()))
                           for k in self.keys]
        self.blocked_mask = [_mask(b) for b in self.blocked_by]
        self.conflicting = [tuple(li[a] for a in problem.conflicting.get(k, ()))
                            for k in self.keys]
        conflict = [[False] * m for _ in range(m)]
        for ka, kb in problem.conflicts:
            conflict[li[ka]][li[kb]] = True
        # (a, b): an object at ``a`` blocks one at ``b``, or ``a`` is ``b``, or they
        # overlap: nothing may be put at ``a`` while an object stands at ``b``
        keepout = [row[:] for row in conflict]
        for i in range(m):
            keepout[i][i] = True
        for ka, kb in problem.blocks:
            keepout[li[ka]][li[kb]] = True
        self.conflict_row = [_mask(b for b in range(m) if conflict[a][b]) for a in range(m)]
        self.conflict_col = [_mask(a for a in range(m) if conflict[a][b]) for b in range(m)]
        self.keepout_row = [_mask(b for b in range(m) if keepout[a][b]) for a in range(m)]
        self.keepout_col = [_mask(a for a in range(m) if keepout[a][b]) for b in range(m)]
        self.support = [oi[problem.support[k]] if k in problem.support else -1
                        for k in self.keys]
        self.home = tuple(li[f"home({x})"] for x in self.ids)
        self.fits = [tuple(li[k] for k in problem.fits.get(x, ())) for x in self.ids]
        self.fits_mask = [_mask(f) for f in self.fits]
        self.min_put = [min((self.travel[d] for d in f), default=0) for f in self.fits]
        # the locations in the order of their travel (ties: by index): the nearest first
        self.by_travel = sorted(range(m), key=lambda d: (self.travel[d], d))
        # the locations whose support is each object (on(Y), a home on Y)
        self.on_mask = [0] * len(self.ids)
        for d, y in enumerate(self.support):
            if y >= 0:
                self.on_mask[y] |= 1 << d
        g = problem.goal
        self.targets = tuple(oi[t] for t in g.targets)
        self.hold = g.goal is Goal.HOLD
        self.per_target = 1 if self.hold else 2
        self.returning = frozenset(oi[x] for x in problem.returning)

    def nearest(self, mask: int) -> int:
        """The least travel to a location of the bit set ``mask`` (not empty)."""
        for d in self.by_travel:
            if mask >> d & 1:
                return self.travel[d]
        raise ValueError("empty set of locations")

    def nearest_place(self, mask: int) -> int:
        """The location of the bit set ``mask`` (not empty) with the least travel (ties:
        the lowest index)."""
        for d in self.by_travel:
            if mask >> d & 1:
                return d
        raise ValueError("empty set of locations")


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


def move_floor(tb: Tables, pos: tuple[int, ...]) -> int:
    """The least travel of any move from ``pos`` on beyond the movers' first ones: of an
    object's first move (the grasp where it stands, a put-down at its nearest place) or
    of a later one (the grasp and the put-down both at places it fits)."""
    return min((min(tb.travel[p], tb.min_put[y]) + tb.min_put[y]
                for y, p in enumerate(pos) if p != GONE and tb.fits[y]), default=0)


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
