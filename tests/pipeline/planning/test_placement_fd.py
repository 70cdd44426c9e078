"""Placement plans agree in cost with Fast Downward's optimal search (A* + LM-cut) on the
PDDL writer's encoding of the same problems; skipped only when the wheel is missing."""

from __future__ import annotations

import pytest

from pipeline.planning import PlacementGoal, PlacementPlanner, PlacementProblem, to_pddl
from pipeline.planning.pddl import cost_of, moves_from_actions
from pipeline.planning.placement_model import moves_violation
from tests.pipeline.planning import tables
from tests.pipeline.planning.external import fd_available, solve_fd, solve_pyperplan

SMALL = [
    ("trap hold", tables.greedy_trap, lambda s: PlacementGoal.of(s.target)),
    ("trap give restore", tables.greedy_trap,
     lambda s: PlacementGoal.of(s.target, "give", restore=True)),
]


def test_pddl_writer_encodes_the_problem_and_reads_plans_back() -> None:
    trap = tables.greedy_trap()
    problem = PlacementProblem.build(trap.kb, trap.workspace, PlacementGoal.of(1))
    task = to_pddl(problem)
    assert ":action-costs" in task.domain and "(:metric minimize (total-cost))" in task.problem
    assert "(:goal (and (holding o1)))" in task.problem
    plain = to_pddl(problem, costs=False)
    assert "total-cost" not in plain.domain + plain.problem
    # the grasp of 1 needs the places that block its home empty
    grasp = task.domain.split("(:action grasp_o1_home-1")[1].split("(:action")[0]
    assert "(empty home-2)" in grasp and "(empty home-3)" in grasp
    asp = PlacementPlanner(trap.workspace).plan(trap.kb, PlacementGoal.of(1))
    names = [f"{s.action.value}_o{s.object_id}_{(s.location or '').replace('(', '-')}"
             .replace(")", "").replace(",", "-") for s in asp.steps]
    assert moves_from_actions(task, names) == list(asp.moves)
    assert cost_of(asp.cost.actions * 1_000_000 + asp.cost.travel_mm) == asp.cost


@pytest.mark.slow
@pytest.mark.skipif(not fd_available(), reason="unified-planning / up-fast-downward not installed")
@pytest.mark.parametrize(("name", "make", "goal"), SMALL, ids=[s[0] for s in SMALL])
def test_costs_agree_with_fast_downward_optimal(name: str, make, goal) -> None:  # type: ignore[no-untyped-def]
    scene = make()
    g = goal(scene)
    problem = PlacementProblem.build(scene.kb, scene.workspace, g)
    asp = PlacementPlanner(scene.workspace).solve(problem)
    assert asp.stats is not None and asp.stats.proven_optimal
    fd = solve_fd(problem, "fd-opt", time_limit_s=120)
    assert fd.plan is not None, fd.status
    assert moves_violation(problem, fd.plan.moves) is None
    assert fd.plan.cost == asp.cost, name


@pytest.mark.slow
def test_action_counts_agree_with_pyperplan() -> None:
    trap = tables.greedy_trap()
    problem = PlacementProblem.build(trap.kb, trap.workspace, PlacementGoal.of(1))
    py = solve_pyperplan(problem, time_limit_s=60)
    assert py.plan is not None, py.status
    asp = PlacementPlanner(trap.workspace).solve(problem)
    assert py.plan.cost.actions == asp.cost.actions
