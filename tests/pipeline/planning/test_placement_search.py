"""The A* placement planner: optimal like clingo, and on crowded tables where the greedy
baseline blocks itself, a proven-optimal plan that the validator and the simulator pass."""

from __future__ import annotations

import pytest

from pipeline.planning import (
    GreedyFailure,
    GreedyPlacementPlanner,
    PlacementGoal,
    PlacementPlanner,
    PlacementProblem,
    PlannerConfig,
    PlanningTimeoutError,
    SearchPlacementPlanner,
    check_placed_plan,
    make_placement_planner,
)
from pipeline.planning.placement_model import moves_violation
from pipeline.planning.placement_search import action_bound
from sim.execute_placed import execute_placed_plan
from tests.pipeline.planning import tables

# crowded_table(16, 1): the greedy baseline blocks itself, and every plan needs one move
# more than the lower bound (two actions): search is needed
CROWDED = (16, 1)


@pytest.mark.parametrize(("name", "make", "goal"), [
    ("trap hold", tables.greedy_trap, lambda s: PlacementGoal.of(s.target)),
    ("trap give restore", tables.greedy_trap,
     lambda s: PlacementGoal.of(s.target, "give", restore=True)),
    ("table1", tables.table1, lambda s: PlacementGoal.of(3)),
    ("crowded 10 two targets", lambda: tables.crowded_table(10),
     lambda s: PlacementGoal.of([s.target, 2], "give")),
])
def test_costs_agree_with_clingos_proven_optimum(name: str, make, goal) -> None:  # type: ignore[no-untyped-def]
    scene = make()
    g = goal(scene)
    problem = PlacementProblem.build(scene.kb, scene.workspace, g)
    asp = PlacementPlanner(scene.workspace).solve(problem)
    star = SearchPlacementPlanner(scene.workspace).solve(problem)
    assert asp.stats is not None and asp.stats.proven_optimal
    assert star.stats is not None and star.stats.proven_optimal
    assert star.cost == asp.cost, name
    assert moves_violation(problem, star.moves) is None
    check_placed_plan(scene.kb, scene.workspace, star)


def test_crowded_scene_where_greedy_blocks_itself() -> None:
    scene = tables.crowded_table(*CROWDED)
    goal = PlacementGoal.of(scene.target)
    problem = PlacementProblem.build(scene.kb, scene.workspace, goal)
    with pytest.raises(GreedyFailure, match="blocked itself"):
        GreedyPlacementPlanner(scene.workspace).solve(problem)
    p = make_placement_planner("astar", scene.workspace).plan(scene.kb, goal)
    assert p.stats is not None and p.stats.proven_optimal
    assert p.stats.bound == p.cost
    # more than the blockers' lower bound: one of them must move twice, or another object
    assert p.cost.actions == problem.lower_bound() + 2
    assert moves_violation(problem, p.moves) is None
    check_placed_plan(scene.kb, scene.workspace, p)
    run = execute_placed_plan(tables.sim_scene(scene), p.poses)
    assert run.final.held is not None and run.final.held.id == scene.target
    assert [s.object_id for s in run.steps] == [s.object_id for s in p.steps]


@pytest.mark.slow
def test_crowded_optimum_agrees_with_clingo() -> None:
    scene = tables.crowded_table(*CROWDED)
    problem = PlacementProblem.build(scene.kb, scene.workspace, PlacementGoal.of(scene.target))
    asp = PlacementPlanner(scene.workspace, PlannerConfig(time_limit_s=120.0)).solve(problem)
    assert asp.stats is not None and asp.stats.proven_optimal
    star = SearchPlacementPlanner(scene.workspace).solve(problem)
    assert star.cost == asp.cost
    # the bound the portfolio hands clingo is proven, and here it is tight
    assert problem.lower_bound() < action_bound(problem) == asp.cost.actions


def test_portfolio_returns_the_proven_optimum() -> None:
    scene = tables.greedy_trap()
    goal = PlacementGoal.of(scene.target)
    p = make_placement_planner("portfolio", scene.workspace,
                               PlannerConfig(time_limit_s=60.0)).plan(scene.kb, goal)
    q = PlacementPlanner(scene.workspace).plan(scene.kb, goal)
    assert p.stats is not None and p.stats.proven_optimal and p.cost == q.cost


def test_time_limit_gives_a_reason_or_a_valid_unproven_plan() -> None:
    scene = tables.crowded_table(30)
    problem = PlacementProblem.build(scene.kb, scene.workspace, PlacementGoal.of(scene.target))
    try:
        p = SearchPlacementPlanner(scene.workspace, PlannerConfig(time_limit_s=0.2)).solve(
            problem)
    except PlanningTimeoutError as err:
        assert "time limit of 0.2 s" in str(err)
    else:
        assert p.stats is not None and p.stats.bound is not None
        assert p.stats.bound <= p.cost
        assert moves_violation(problem, p.moves) is None


def test_the_guided_first_plan_is_legal_and_short() -> None:
    # crowded_table(20, 23): the greedy baseline blocks itself; the best-first search on
    # the weaker bound finds a plan two moves over the fewest (19 actions) at once
    from pipeline.planning.budget import Deadline
    from pipeline.planning.placement_bound import Tables
    from pipeline.planning.placement_search import _cost, _guided

    scene = tables.crowded_table(20, 23)
    problem = PlacementProblem.build(scene.kb, scene.workspace, PlacementGoal.of(scene.target))
    tb = Tables(problem)
    moves = _guided(tb, Deadline.start(None), 1000)
    assert moves is not None and moves_violation(problem, moves) is None
    assert action_bound(problem) <= _cost(tb, moves)[0] <= action_bound(problem) + 4
    assert _guided(tb, Deadline.start(None), 1000) == moves   # deterministic


def test_the_discrepancy_search_finds_the_fewest_actions() -> None:
    # crowded_table(16, 1): every plan needs one move more than the blockers' bound; the
    # limited discrepancy search finds one at the start's bound (which is that), and
    # none below it
    from pipeline.planning.budget import Deadline
    from pipeline.planning.placement_bound import BoundCache, Tables
    from pipeline.planning.placement_search import _cost, _discrepancies

    scene = tables.crowded_table(*CROWDED)
    problem = PlacementProblem.build(scene.kb, scene.workspace, PlacementGoal.of(scene.target))
    tb = Tables(problem)
    fewest = action_bound(problem)
    cache = BoundCache()
    assert _discrepancies(tb, fewest - 2, Deadline.start(None), cache, 500) is None
    moves = _discrepancies(tb, fewest, Deadline.start(None), cache, 500)
    assert moves is not None and moves_violation(problem, moves) is None
    assert _cost(tb, moves)[0] == fewest
