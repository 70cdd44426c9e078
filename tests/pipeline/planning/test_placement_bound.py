"""The A* placement planner's bound: order-aware, admissible, and ``within`` decides
exactly what the bound's actions say."""

from __future__ import annotations

import heapq
import random
from collections.abc import Iterator

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from pipeline.planning import PlacementGoal, PlacementPlanner, PlacementProblem, placement_order
from pipeline.planning.budget import Deadline
from pipeline.planning.placement_bound import (
    GONE,
    BoundCache,
    Tables,
    _allowed,
    _later,
    _one_more_options,
    blockers,
    heuristic,
    occupied,
    within,
)
from pipeline.planning.placement_bound import _state as _bound_state
from pipeline.planning.placement_order import _cycle, _ordered_match
from pipeline.planning.placement_search import _cheaper_rest, _is_goal, _step, _successors
from pipeline.planning.placement_tables import move_floor
from tests.pipeline.planning import tables


def _crowded(n: int, seed: int) -> Tables:
    """The bound's tables of ``tables.crowded_table(n, seed)``, goal hold its target."""
    scene = tables.crowded_table(n, seed)
    return Tables(PlacementProblem.build(scene.kb, scene.workspace,
                                         PlacementGoal.of(scene.target)))


def _walk(tb: Tables, seed: int, steps: int) -> Iterator[tuple[int, ...]]:
    """The first ``steps`` states of a random walk from the start along move actions
    (seeded; it ends early where no move is left)."""
    rng = random.Random(seed)
    pos = tuple(tb.home)
    for k in range(steps):
        yield pos
        moves = [s for s in _successors(tb, pos) if s[0][0] == "move"]
        if not moves or k == steps - 1:
            return
        pos = rng.choice(moves)[1]


def _state(tb: Tables, moves: list[tuple[str, int, str | None]]) -> tuple[int, ...]:
    pos = list(tb.home)
    for kind, x, dest in moves:
        pos[tb.ids.index(x)] = GONE if kind == "fetch" else tb.keys.index(str(dest))
    return tuple(pos)


def test_the_bound_sees_a_support_that_must_come_home_first() -> None:
    # crowded_table(30, 0): 6 went on the target 29 first; 22 (in front of 29, so of 6
    # on it) is left to move, and its only place clear of 29 is on 6, once 6 is home:
    # but 6 can only be grasped after 22 has gone. The matching alone (22 on 6, 6 home)
    # says 2 moves and the fetch; the order says one more.
    scene = tables.crowded_table(30, 0)
    problem = PlacementProblem.build(scene.kb, scene.workspace, PlacementGoal.of(29))
    tb = Tables(problem)
    pos = _state(tb, [("move", 6, "on(29)"), ("move", 12, "on(15)"), ("move", 5, "on(27)"),
                      ("move", 11, "on(26)"), ("move", 30, "on(24)"), ("move", 18, "on(13)"),
                      ("move", 4, "on(21)"), ("move", 10, "on(25)"), ("move", 17, "on(20)"),
                      ("move", 23, "on(19)"), ("move", 3, "on(8)"), ("move", 9, "on(2)"),
                      ("move", 16, "on(1)"), ("move", 28, "on(14)")])
    assert heuristic(tb, pos)[0] == 7
    assert not within(tb, pos, 5) and within(tb, pos, 7)
    # and indeed: every move from here leaves at least 5 actions to go
    assert all(da + heuristic(tb, nxt)[0] >= 7 for _, nxt, da, _ in _successors(tb, pos))


@pytest.mark.parametrize(("n", "seed"), [(12, 0), (12, 3), (16, 1)])
def test_within_agrees_with_the_bounds_actions(n: int, seed: int) -> None:
    tb = _crowded(n, seed)
    checked = 0
    for pos in _walk(tb, seed, 12):
        a = heuristic(tb, pos)[0]
        for budget in range(a - 3, a + 6):
            assert within(tb, pos, budget) == (a <= budget), (pos, budget)
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize(("name", "make", "goal"), [
    ("trap", tables.greedy_trap, lambda s: PlacementGoal.of(s.target)),
    ("table1", tables.table1, lambda s: PlacementGoal.of(3)),
    pytest.param("crowded 16 1", lambda: tables.crowded_table(16, 1),
                 lambda s: PlacementGoal.of(s.target), marks=pytest.mark.slow),
    ("crowded 10 give", lambda: tables.crowded_table(10),
     lambda s: PlacementGoal.of([s.target, 2], "give")),
])
def test_the_bound_never_exceeds_the_rest_of_an_optimal_plan(name: str, make, goal) -> None:  # type: ignore[no-untyped-def]
    scene = make()
    problem = PlacementProblem.build(scene.kb, scene.workspace, goal(scene))
    best = PlacementPlanner(scene.workspace).solve(problem)
    assert best.stats is not None and best.stats.proven_optimal
    tb = Tables(problem)
    steps = list(best.moves)
    for k in range(len(steps) + 1):
        pos = _state(tb, steps[:k])
        rest = [s for s in best.steps if s.step >= sum(
            2 if m[0] == "move" or not tb.hold else 1 for m in steps[:k])]
        remaining = (len(rest), sum(s.travel_mm for s in rest))
        assert heuristic(tb, pos) <= remaining, (name, k)
        # told that no way has fewer actions than the rest (true: the plan is optimal)
        told = heuristic(tb, pos, at_least=remaining[0])
        assert told <= remaining and told[0] == remaining[0], (name, k)


def _least_ordered(tb: Tables, st: object, rows: list[int], allowed: list[int],
                   single: list[int], stay: int = 0) -> int | None:
    """The least ordered matching by exhaustive branch and bound (every branch, pruned
    only by the best found): an independent check of ``_ordered_match``."""
    pos = st.pos  # type: ignore[attr-defined]
    index = {x: i for i, x in enumerate(single)}
    srcs = [pos[x] for x in single]
    init = [[index[u] for u in st.blockers_of(tb, y) if u in index]  # type: ignore[attr-defined]
            for y in single]
    rd = len(rows)
    twice = next(((r, pos[x], [index[u] for u in st.blockers_of(tb, x)  # type: ignore[attr-defined]
                               if u in index],
                   [index[y] for y in single if x in st.blockers_of(tb, y)])  # type: ignore[attr-defined]
                  for r, x in enumerate(rows) if x not in index), None)
    best: int | None = None
    todo: list[frozenset[tuple[int, int]]] = [frozenset()]
    tried = set(todo)
    while todo:
        ban = todo.pop()
        ok = np.zeros((len(rows), len(tb.keys)), dtype=bool)
        for r, mask in enumerate(allowed):
            ok[r, [d for d in range(len(tb.keys)) if mask >> d & 1]] = True
        first = [d for d in range(len(tb.keys)) if stay >> d & 1]
        for r, d in ban:
            if r == rd:
                first.remove(d)
            else:
                ok[r, d] = False
        cost = np.where(ok, tb.travel_np, 10**12)
        ri, ci = linear_sum_assignment(cost)
        total = int(cost[ri, ci].sum())
        dest = {int(r): int(c) for r, c in zip(ri, ci, strict=True)}
        if stay:   # the first put-down of the mover that moves twice: any place left
            if not first:
                continue
            d1 = min(first, key=lambda d: (tb.travel[d], tb.by_travel.index(d)))
            dest[rd] = d1
            total += 2 * tb.travel[d1]
        if total >= 10**12 or (best is not None and total >= best):
            continue
        cycle = _cycle(tb, rows, dest, index, srcs, init,
                       None if twice is None else (*twice, rd, dest[rd]))
        if cycle is None:
            best = total
            continue
        for arc in cycle:
            if (child := ban | {arc}) not in tried:
                tried.add(child)
                todo.append(child)
    return best


@pytest.mark.parametrize(("n", "seed", "moves"), [
    # here the first matching that admitted an order used to be returned, not the least
    # (the bound said 7,625 mm where 7,614 is the least ordered matching)
    (16, 7, [("move", 2, "on(6)"), ("move", 4, "on(8)")]),
    (14, 5, [("move", 6, "on(2)"), ("move", 6, "cell(2,3)"), ("move", 4, "on(2)"),
             ("move", 10, "on(1)"), ("move", 5, "cell(1,2)"), ("move", 11, "on(8)"),
             ("move", 4, "on(7)"), ("move", 9, "on(12)")]),
])
def test_the_ordered_matching_is_the_least(n: int, seed: int,
                                           moves: list[tuple[str, int, str | None]],
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    # uncapped: past ``_MATCHINGS`` matchings the bound is the least open one (lower)
    monkeypatch.setattr(placement_order, "_MATCHINGS", 10**6)
    tb = _crowded(n, seed)
    pos = _state(tb, moves)
    occ = occupied(pos)
    left, seen = blockers(tb, pos, occ)
    st = _bound_state(tb, pos, occ, seen, sorted(seen - set(left)))
    later = _later(tb, st)
    shapes = [_allowed(tb, st, later=later)]
    shapes += [make() for _, _, make in _one_more_options(tb, st, later)]
    checked = 0
    for a in shapes:
        if a is not None and _ordered_match(tb, st, *a) is not None:
            assert _ordered_match(tb, st, *a) == _least_ordered(tb, st, *a)
            checked += 1
    assert checked >= 2


def test_the_cache_decides_like_within() -> None:
    tb = _crowded(16, 1)
    cache = BoundCache()
    for pos in _walk(tb, 1, 10):
        a = heuristic(tb, pos)[0]
        # tight budgets first, so the cache holds partial answers the looser ones reuse
        for budget in [a - 1, a + 1, a, a + 3, a - 2, a + 2]:
            assert cache.within(tb, pos, budget) == within(tb, pos, budget) == (a <= budget)
        lo, hi = cache.levels[pos]
        assert lo == hi == a


@pytest.mark.parametrize(("n", "seed"), [(16, 1), (14, 5)])
def test_the_travel_cutoff_weakens_only_pruned_states(n: int, seed: int) -> None:
    # with the cutoffs A* passes (the best plan's cost minus g): the bound is never
    # above the full one, and equal wherever the state is not pruned by it
    tb = _crowded(n, seed)
    weakened = 0
    for pos in _walk(tb, seed, 10):
        full = heuristic(tb, pos)
        for da in (0, 2):
            for dt in (-400, -50, 0, 1, 300):
                cut = heuristic(tb, pos, cutoff=full[0] + da, travel_cutoff=full[1] + dt)
                assert cut <= full
                if (full[0], full[1]) < (full[0] + da, full[1] + dt):
                    assert cut == full, (pos, da, dt)
                weakened += cut != full
    assert weakened > 0


@pytest.mark.parametrize(("n", "seed"), [(16, 1), (14, 5)])
def test_a_known_least_number_of_actions_only_raises_the_bound(n: int, seed: int) -> None:
    # at_least: the bound of the ways with at least that many actions, never below the
    # plain bound, with exactly the actions asked for when they exceed it
    tb = _crowded(n, seed)
    raised = 0
    for pos in _walk(tb, seed, 10):
        full = heuristic(tb, pos)
        for extra in (-2, 0, 2, 4, 6):
            told = heuristic(tb, pos, at_least=full[0] + extra)
            assert told >= full, (pos, extra)
            assert told[0] == max(full[0], full[0] + extra) or told[0] == full[0] + 4
            if extra <= 0:
                assert told == full
            raised += told[1] > full[1]
    assert raised > 0


def _exact(tb: Tables, pos: tuple[int, ...], actions: int) -> tuple[int, int] | None:
    """The least (actions, travel) from ``pos`` to the goal with at most ``actions``
    actions, by uniform-cost search over every legal move (no bound, nothing pruned but
    dearer ways to a state): the reference the bound must never exceed."""
    best = {pos: (0, 0)}
    heap = [(0, 0, 0, pos)]
    count = 0
    while heap:
        a, t, _, p = heapq.heappop(heap)
        if best[p] < (a, t):
            continue
        if _is_goal(tb, p):
            return a, t
        for _, nxt, da, dt in _successors(tb, p):
            c = (a + da, t + dt)
            if c[0] <= actions and best.get(nxt, (actions + 1, 0)) > c:
                best[nxt] = c
                count += 1
                heapq.heappush(heap, (*c, count, nxt))
    return None


def _exact_with(tb: Tables, pos: tuple[int, ...], actions: int) -> int | None:
    """The least travel from ``pos`` to the goal of a way with exactly ``actions``
    actions, by uniform-cost search over (state, actions so far)."""
    best = {(pos, 0): 0}
    heap = [(0, 0, 0, pos)]
    count = 0
    while heap:
        t, a, _, p = heapq.heappop(heap)
        if best[p, a] < t:
            continue
        if _is_goal(tb, p) and a == actions:
            return t
        for _, nxt, da, dt in _successors(tb, p):
            key = (nxt, a + da)
            if key[1] <= actions and best.get(key, t + dt + 1) > t + dt:
                best[key] = t + dt
                count += 1
                heapq.heappush(heap, (t + dt, a + da, count, nxt))
    return None


def test_the_bound_told_more_actions_never_exceeds_exhaustive_search() -> None:
    # a way with more actions than the movers' first moves and the fetch has moves
    # beyond them, each at least the least move's travel (``move_floor``)
    tb = _crowded(12, 0)
    checked = tight = 0
    for seed in (1, 2):
        for pos in _walk(tb, seed, 25):
            h = heuristic(tb, pos)
            if h[0] > 1:
                continue
            for more in (2, 4):
                told = heuristic(tb, pos, at_least=h[0] + more)
                exact = _exact_with(tb, pos, h[0] + more)
                assert told[0] == h[0] + more
                assert exact is not None and told[1] <= exact, (seed, pos, more, told, exact)
                checked += 1
                tight += told[1] == exact
    assert checked >= 20 and tight >= 8   # exact there: any overestimate fails


def test_the_bound_never_exceeds_exhaustive_search() -> None:
    # crowded_table(14, 0) after these moves: one more move than the movers' is needed,
    # and where a mover that moves twice waits matters: the bound says 7 actions and
    # 4,097 mm, exactly what exhaustive search finds (3,931 before the first put-down of
    # a mover that moves twice was a row of its matching, 3,960 while that put-down
    # could be on an object away from home that does not move)
    tb = _crowded(14, 0)
    pos = _state(tb, [
        ("move", 4, "cell(2,2)"), ("move", 5, "on(12)"), ("move", 2, "cell(2,3)"),
        ("move", 3, "on(13)"), ("move", 10, "on(9)"), ("move", 1, "on(8)"),
        ("move", 1, "home(1)"), ("move", 10, "on(8)"), ("move", 10, "home(10)"),
        ("move", 8, "on(10)"), ("move", 8, "on(1)"), ("move", 10, "on(9)"),
        ("move", 10, "on(6)"), ("move", 9, "cell(1,2)"), ("move", 9, "home(9)"),
        ("move", 8, "on(9)")])
    assert heuristic(tb, pos) == (7, 4097) == _exact(tb, pos, 7)
    # and on every state with a bound of at most 5 actions of four random walks on two
    # tables (the bound with one move more than the movers' on 14 of 76)
    checked = more = 0
    for n, table, seed in [(n, table, seed) for n, table in ((12, 0), (12, 3))
                           for seed in range(4)]:
        tb = _crowded(n, table)
        for pos in _walk(tb, seed, 25):
            h = heuristic(tb, pos)
            if h[0] > 5:
                continue
            exact = _exact(tb, pos, h[0])
            assert exact is None or h <= exact, (n, table, seed, pos, h, exact)
            occ = occupied(pos)
            left, seen = blockers(tb, pos, occ)
            checked += 1
            more += h[0] > 2 * len(seen - set(left)) + 1
    assert checked >= 60 and more >= 10


def test_the_bound_with_two_moves_more_never_exceeds_exhaustive_search() -> None:
    # told that no way has fewer than two moves more than the movers' one each (and the
    # fetch): the bound of those ways (``placement_two.two_more``: only movers and the
    # target move, or one or two other objects) against the least travel of a way with
    # exactly that many actions, on random-walk states of crowded_table(12, 0) with one
    # mover (exhaustive search on more is too slow for a test)
    tb = _crowded(12, 0)
    checked = raised = tight = 0
    for seed in (0, 1):
        for pos in _walk(tb, seed, 25):
            occ = occupied(pos)
            left, seen = blockers(tb, pos, occ)
            movers = seen - set(left)
            more = 2 * len(movers) + tb.per_target * len(left) + 4
            if len(movers) != 1 or heuristic(tb, pos)[0] > more:
                continue
            told = heuristic(tb, pos, at_least=more)
            plain = (sum(tb.travel[pos[t]] for t in left)
                     + sum(tb.travel[pos[x]] + tb.min_put[x] for x in movers)
                     + 2 * move_floor(tb, pos))
            exact = _exact_with(tb, pos, more)
            assert told[0] == more and told[1] >= plain
            assert exact is None or told[1] <= exact, (seed, pos, told, exact)
            checked += 1
            raised += told[1] > plain
            tight += told[1] == exact
    assert checked >= 15 and raised >= 10, (checked, raised)
    # and a state with two movers where it is exactly the optimum: 9 actions, 4,755 mm
    # (4,713 with each mover's nearest place and the least move twice)
    pos = _state(tb, [("move", 1, "on(9)"), ("move", 2, "on(8)"), ("move", 4, "on(6)"),
                      ("move", 5, "on(12)"), ("move", 7, "on(11)"), ("move", 10, "cell(1,0)")])
    assert heuristic(tb, pos) == (5, 2751)   # (the bound of the fewest actions)
    assert heuristic(tb, pos, at_least=9) == (9, 4755) == (9, _exact_with(tb, pos, 9))


def test_the_ordered_two_more_shapes_never_exceed_exhaustive_search() -> None:
    # walk states with two or three movers, told that no way has fewer than two moves
    # more than the movers' one each: the bound of those ways (``placement_two``: two
    # other objects moving once each in an order with the movers, a mover moving twice
    # with another object, two movers twice, ...) is exactly the least travel of a way
    # with that many actions on each (before the order-aware shapes: the second value)
    cases = [((12, 0, 0), 21, 4788, 4766), ((12, 0, 0), 24, 4817, 4792),
             ((12, 0, 3), 9, 6091, 5844), ((12, 0, 3), 10, 6113, 5866),
             ((12, 3, 2), 5, 5753, 5627), ((10, 1, 3), 4, 5766, 5709),
             ((12, 2, 3), 25, 5934, 5823)]
    tbs: dict[tuple[int, int], Tables] = {}
    for (n, table, seed), step, value, _before in cases:
        tb = tbs.setdefault((n, table), _crowded(n, table))
        pos = list(_walk(tb, seed, step + 1))[step]
        left, seen = blockers(tb, pos, occupied(pos))
        movers = seen - set(left)
        more = 2 * len(movers) + tb.per_target * len(left) + 4
        assert 2 <= len(movers) <= 3 and heuristic(tb, pos)[0] <= more
        told = heuristic(tb, pos, at_least=more)
        assert told == (more, value) == (more, _exact_with(tb, pos, more)), (n, table, seed,
                                                                            step, told)


def test_a_cheaper_rest_is_found_only_where_one_exists() -> None:
    # the search for a cheaper rest of a plan (before A*, placement_search._cheaper):
    # asked for less than the least cost of a way it finds none and says so; asked for
    # one millimetre more it finds a legal way of exactly the least
    tb = _crowded(12, 0)
    checked = 0
    for pos in _walk(tb, 0, 25):
        least = _exact(tb, pos, 5)
        if least is None or heuristic(tb, pos)[0] != least[0]:
            continue
        actions, travel = least
        assert _cheaper_rest(tb, pos, actions, travel, Deadline.start(None)) == (None, True)
        rest, ended = _cheaper_rest(tb, pos, actions, travel + 1, Deadline.start(None))
        assert ended and rest is not None
        at, done = pos, [0, 0]
        for mv in rest:
            kind, x, _ = mv
            done[1] += tb.travel[at[tb.index[x]]]
            nxt = _step(tb, at, mv)
            assert nxt is not None
            at = nxt
            if kind == "move":
                done[1] += tb.travel[at[tb.index[x]]]
            done[0] += 2 if kind == "move" else tb.per_target
        assert _is_goal(tb, at) and tuple(done) == least
        checked += 1
    assert checked >= 5
