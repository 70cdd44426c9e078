"""The order-aware matching of the A* placement planner's bound (:mod:`.placement_bound`).

:func:`_ordered_match` assigns the objects that move to final places at the least
travel (``scipy.optimize.linear_sum_assignment``) such that the moves admit an order
(:func:`_cycle`): a mover goes after every mover that blocks it now, after every one
whose place its final place keeps out, after the object it is put on; the mover that
moves twice (a plan with one move more than the movers' one each) is two moves, its
first put-down a row of its own (``docs/planning.md``, "Placement mode: the A*
planner"). A cycle is broken by branch and bound: each branch forbids one of the
cycle's put-downs, best first.
"""

from __future__ import annotations

import heapq
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeline.planning.placement_tables import Tables, _bits

if TYPE_CHECKING:
    from pipeline.planning.placement_bound import _State

__all__: list[str] = []

_BIG = 10**12         # a forbidden pair of the matching
_MATCHINGS = 64       # matchings of one order-aware bound (then its least open bound)
# the mover that moves twice: its row, its place now, the nodes before and after its
# first move, the row of its first put-down and the place of it
_Twice = tuple[int, int, list[int], list[int], int, int]


def _assignment() -> Any:
    """SciPy's ``linear_sum_assignment``, imported on first use: ``scipy.optimize`` takes
    about 2 s to import, which every ``kejia`` command that loads the planner paid even
    when it never plans with placement (``kejia --help`` included)."""
    from scipy.optimize import linear_sum_assignment

    return linear_sum_assignment


def _assign(tb: Tables, allowed: list[int], dear: list[tuple[int, int]] | None = None
            ) -> tuple[int, dict[int, int]] | None:
    """The least travel of an assignment of the rows to distinct places of ``allowed``
    (a bit set per row) and each row's place (``None``: none). ``dear``: per row, places
    (a bit set) it may also take at a surcharge (the pair's second)."""
    union = 0
    for r, a in enumerate(allowed):
        union |= a
        if dear is not None:
            union |= dear[r][0]
    cols = list(_bits(union))
    if len(cols) < len(allowed):
        return None
    ok = _matrix(allowed, tb.m)[:, cols]
    cost = np.where(ok, tb.travel_np[cols], _BIG)
    if dear is not None:
        at = {d: i for i, d in enumerate(cols)}
        for r, (mask, c) in enumerate(dear):
            for d in _bits(mask):
                if not ok[r, at[d]]:
                    cost[r, at[d]] = tb.travel[d] + c
    ri, ci = _assignment()(cost)
    total = int(cost[ri, ci].sum())
    if total >= _BIG:
        return None
    return total, {int(r): cols[c] for r, c in zip(ri, ci, strict=True)}


def _matrix(masks: list[int], m: int) -> np.ndarray:
    """Bit sets of locations as the rows of a boolean matrix of ``m`` columns."""
    width = (m + 7) // 8
    buf = b"".join(mk.to_bytes(width, "little") for mk in masks)
    flat = np.unpackbits(np.frombuffer(buf, dtype=np.uint8), bitorder="little")
    return flat.reshape(len(masks), width * 8)[:, :m].astype(bool)


def _ordered_match(tb: Tables, st: _State, rows: list[int], allowed: list[int],
                   single: list[int], stay: int = 0, ordered: bool = True,
                   least: bool = True, stop: int | None = None,
                   loose: frozenset[int] = frozenset()) -> int | None:
    """The least travel of an assignment of ``rows`` to distinct ``allowed`` places that
    admits an order (the module doc; each object of ``single`` moves once). Branch and
    bound over the assignments of a cycle's put-downs (each branch forbids one), best
    first: a branch's matching dearer than its parent's waits behind the open branches
    that may be cheaper, so the first that admits an order is the least; at most
    ``_MATCHINGS`` matchings, past that the least open bound (admissible).
    ``ordered=False``: the least matching, whatever its order constraints.
    ``least=False``: whether there is one only (the first found that admits an order, or
    past the matchings the least open bound: ``None`` exactly when the least is).
    ``stop``: once the least open bound reaches it, that bound (the caller needs no
    more). ``stay``: the places of the first put-down of the mover that moves twice (the
    row not in ``single``; a row ``len(rows)`` of its own, the put-down and the grasp
    there: twice the travel). ``loose``: objects of ``single`` that move twice too, each
    node standing for its last move only (their first put-downs are not in the
    matching): nothing is ordered by where they stand now but their last moves' own
    constraints (after what blocks them now, after what their final places keep out)."""
    pos = st.pos
    index = {x: i for i, x in enumerate(single)}
    srcs = [pos[x] for x in single]
    # init[v]: u -> v, u blocks v now
    init = [[index[u] for u in st.blockers_of(tb, y) if u in index and u not in loose]
            for y in single]
    # the mover that moves twice (a row that is not in ``single``): its first move is
    # after what blocks it now and before what it blocks now
    rd = len(rows)
    twice: tuple[int, int, list[int], list[int]] | None = None
    for r, x in enumerate(rows):
        if x not in index:
            twice = (r, pos[x], [index[u] for u in st.blockers_of(tb, x)
                                 if u in index and u not in loose],
                     [index[y] for y in single if x in st.blockers_of(tb, y)])
    # (a bound, the order of pushing, the put-downs forbidden, the matching if computed)
    heap: list[tuple[int, int, frozenset[tuple[int, int]], tuple[int, dict[int, int]] | None]]
    heap = [(0, 0, frozenset(), None)]
    tried: set[frozenset[tuple[int, int]]] = {frozenset()}
    pushed = count = 0
    while heap:
        low, _, ban, done = heapq.heappop(heap)
        if stop is not None and low >= stop:
            return low
        if done is None:
            if count >= _MATCHINGS:
                return low
            count += 1
            ok = allowed
            first = stay
            if ban:
                ok = list(allowed)
                for r, d in ban:
                    if r == rd:
                        first &= ~(1 << d)
                    else:
                        ok[r] &= ~(1 << d)
                if not all(ok) or (stay and not first):
                    continue
            found = _assign(tb, ok)
            if found is None:
                continue
            total, dest = found
            if stay:   # its own row: the nearest place left, twice
                d1 = tb.nearest_place(first)
                dest[rd] = d1
                total += 2 * tb.travel[d1]
            if total > low and least:   # dearer than its parent: after cheaper open ones
                pushed += 1
                heapq.heappush(heap, (total, pushed, ban, (total, dest)))
                continue
        else:
            total, dest = done
        if not ordered:
            return total
        cycle = _cycle(tb, rows, dest, index, srcs, init,
                       None if twice is None or rd not in dest else (*twice, rd, dest[rd]),
                       frozenset(index[y] for y in loose))
        if cycle is None:
            return total
        for arc in cycle:
            child = ban | {arc}
            if child not in tried:
                tried.add(child)
                pushed += 1
                heapq.heappush(heap, (total, pushed, child, None))
    return None


def _cycle(tb: Tables, rows: list[int], dest: dict[int, int], index: dict[int, int],
           srcs: list[int], init: list[list[int]], twice: _Twice | None = None,
           loose: frozenset[int] = frozenset()) -> list[tuple[int, int]] | None:
    """The put-downs ``(row, place)`` on a cycle of the order constraints of
    :func:`_ordered_match` (``None``: they admit an order). ``twice``: the mover that
    moves twice, as two more nodes: its first move (from where it is now, after what
    blocks it now, before what it blocks now and before every put-down whose place keeps
    its place out) and its last (to its final place: after it, after every object whose
    place that final place keeps out, before every put-down on it); an object whose move
    these force between the two must not be kept out by its first put-down's place, nor
    keep that place out with its own (else the put-downs on the way from the first to it
    and on to the last, its own and the first put-down). ``loose``: nodes standing for an
    object's last move, not its first: no constraint from where it stands now."""
    n = len(srcs)
    preds: list[list[tuple[int, tuple[int, int] | None]]] = [
        [(u, None) for u in init[v]] for v in range(n)]
    row_of = {x: r for r, x in enumerate(rows)}
    first = last = rx = xsrc = rd = d1 = -1
    if twice is not None:
        rx, xsrc, before, after, rd, d1 = twice
        first, last = n, n + 1
        fx = dest[rx]
        keep = tb.keepout_row[fx]
        preds.append([(u, None) for u in before])
        preds.append([(first, None), *((w, (rx, fx)) for w in range(n)
                                       if keep >> srcs[w] & 1 and w not in loose),
                      # it is grasped again where it waits: what stands in front of that
                      # place (or on it) has gone by then
                      *((w, (rd, d1)) for w in range(n)
                        if tb.keepout_row[srcs[w]] >> d1 & 1 and w not in loose)])
        for v in after:
            preds[v].append((first, None))
        y = tb.support[d1]
        if y >= 0 and y in index and index[y] not in loose:   # y moves once: home then
            vy = index[y]
            if srcs[vy] == tb.home[y]:   # and leaves only after it has gone
                preds[vy].append((last, (rd, d1)))
            else:                         # and came home before, for good
                ry = row_of.get(y)
                if ry is None or dest[ry] != tb.home[y]:
                    return [(rd, d1)] if ry is None else [(rd, d1), (ry, dest[ry])]
                preds[first].append((vy, (rd, d1)))
    for r, d in dest.items():
        if r == rd or rows[r] not in index:
            continue
        v = index[rows[r]]
        y = tb.support[d]
        if y >= 0 and y in row_of and (y in index or row_of[y] == rx):
            # on y, which moves once or last: y goes home then (and stays), then v on it
            ry = row_of[y]
            if dest[ry] != tb.home[y]:
                return [(r, d), (ry, dest[ry])]
            preds[v].append((index.get(y, last), (r, d)))
        keep = tb.keepout_row[d]
        for w in range(n):
            if w != v and keep >> srcs[w] & 1 and w not in loose:
                preds[v].append((w, (r, d)))
        if first >= 0 and keep >> xsrc & 1:
            preds[v].append((first, (r, d)))
    n = len(preds)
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
    if twice is None:
        return None
    return _between(tb, rows, dest, index, srcs, preds, (first, last, rd, d1), loose)


_Preds = list[list[tuple[int, tuple[int, int] | None]]]


def _between(tb: Tables, rows: list[int], dest: dict[int, int], index: dict[int, int],
             srcs: list[int], preds: _Preds, twice: tuple[int, int, int, int],
             loose: frozenset[int] = frozenset()) -> list[tuple[int, int]] | None:
    """The check of :func:`_cycle` on the objects that move while the mover that moves
    twice stands at its first put-down's place (``twice``: its two nodes, the row and
    the place of that put-down): one forced between its two moves must not stand where
    that place keeps it out, and none forced before its last move may end where it
    keeps that place out (the mover could not be put there, or grasped again)."""
    first, last, rd, d1 = twice
    succ: _Preds = [[] for _ in preds]
    for v, ps in enumerate(preds):
        for u, arc in ps:
            succ[u].append((v, arc))

    def reach(start: int, edges: _Preds) -> dict[int, tuple[int, tuple[int, int] | None] | None]:
        via: dict[int, tuple[int, tuple[int, int] | None] | None] = {start: None}
        todo = [start]
        while todo:
            u = todo.pop()
            for v, arc in edges[u]:
                if v not in via:
                    via[v] = (u, arc)
                    todo.append(v)
        return via

    after, before = reach(first, succ), reach(last, preds)
    row_of = {x: r for r, x in enumerate(rows)}
    keep = tb.keepout_row[d1]
    obj = {v: x for x, v in index.items()}
    for w in range(len(srcs)):
        if w not in before:
            continue
        own = None
        if w not in after or not keep >> srcs[w] & 1 or w in loose:
            r = row_of.get(obj[w])
            if r is None or not tb.keepout_row[dest[r]] >> d1 & 1:
                continue
            own = (r, dest[r])
        arcs = [(rd, d1)] if own is None else [(rd, d1), own]
        for via in ((after, before) if w in after else (before,)):
            link = via[w]
            while link is not None:
                u, arc = link
                if arc is not None:
                    arcs.append(arc)
                link = via[u]
        return arcs
    return None
