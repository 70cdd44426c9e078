"""The A* placement planner's bound: order-aware, admissible, and ``within`` decides
exactly what the bound's actions say."""

from __future__ import annotations

import random

import pytest

from pipeline.planning import PlacementGoal, PlacementPlanner, PlacementProblem
from pipeline.planning.placement_bound import GONE, Tables, heuristic, within
from pipeline.planning.placement_search import _successors
from tests.pipeline.planning import tables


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
    scene = tables.crowded_table(n, seed)
    tb = Tables(PlacementProblem.build(scene.kb, scene.workspace,
                                       PlacementGoal.of(scene.target)))
    rng = random.Random(seed)
    pos = tuple(tb.home)
    checked = 0
    for _ in range(12):
        a = heuristic(tb, pos)[0]
        for budget in range(a - 3, a + 6):
            assert within(tb, pos, budget) == (a <= budget), (pos, budget)
        checked += 1
        moves = [s for s in _successors(tb, pos) if s[0][0] == "move"]
        if not moves:
            break
        pos = rng.choice(moves)[1]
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
