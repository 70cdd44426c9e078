"""Placement mode: where removed objects go, checked by the location model and geometry."""

from __future__ import annotations

import json

import pytest

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning import (
    Action,
    GreedyFailure,
    GreedyPlacementPlanner,
    InvalidPlanError,
    MemoryLimitError,
    NoFreeSpaceError,
    PlacedPlan,
    PlacedStep,
    PlacementError,
    PlacementGoal,
    PlacementPlanner,
    PlacementProblem,
    PlannerConfig,
    PlanningError,
    PlanningTimeoutError,
    UnreachableError,
    Workspace,
    check_placed_plan,
    find_placed_violation,
    plan,
)
from pipeline.planning.placement_model import moves_violation
from tests.pipeline.planning import tables


@pytest.fixture(scope="module")
def t1() -> tables.TableScene:
    return tables.table1()


@pytest.fixture(scope="module")
def t1_plan(t1: tables.TableScene) -> PlacedPlan:
    return PlacementPlanner(t1.workspace).plan(t1.kb, PlacementGoal.of(3))


def _valid(scene: tables.TableScene, p: PlacedPlan, goal: PlacementGoal) -> None:
    assert find_placed_violation(scene.kb, scene.workspace, p) is None
    assert moves_violation(PlacementProblem.build(scene.kb, scene.workspace, goal),
                           p.moves) is None


def test_table1_geometry_gives_the_papers_relations(t1: tables.TableScene,
                                                    table1_kb: KnowledgeBase) -> None:
    for r in Relation:
        assert t1.kb.pairs(r) == table1_kb.pairs(r), r


def test_table1_placement_plan_has_the_papers_length_and_keeps_the_porridge_clear(
        t1: tables.TableScene, t1_plan: PlacedPlan, table1_kb: KnowledgeBase) -> None:
    paper = plan(table1_kb, 3)
    assert len(t1_plan) == len(paper) == 7
    assert sorted(s.object_id for s in t1_plan.steps if s.action is Action.PUTDOWN) == [2, 6, 7]
    _valid(t1, t1_plan, PlacementGoal.of(3))
    assert t1_plan.stats is not None and t1_plan.stats.proven_optimal
    porridge = t1.kb.object(3)
    assert porridge.position is not None and porridge.size is not None
    lo, hi = (porridge.position[1] - porridge.size[1] / 2,
              porridge.position[1] + porridge.size[1] / 2)
    ws = t1.workspace
    for s in t1_plan.steps:
        if s.action is Action.PUTDOWN:
            assert s.location is not None and s.location.startswith("cell("), s
            assert s.support is None and s.pose is not None
            # the whole cell lies beside the porridge's lateral extent: nothing in front
            assert (s.pose[1] + ws.cell_m / 2 <= lo + 1e-9
                    or s.pose[1] - ws.cell_m / 2 >= hi - 1e-9), s
    text = str(t1_plan)
    assert text.startswith("grasp(") and "putdown(" in text and text.endswith("grasp(3,6)")


def test_greedy_blocks_itself_where_the_planner_finds_the_optimum() -> None:
    trap = tables.greedy_trap()
    goal = PlacementGoal.of(trap.target)
    with pytest.raises(GreedyFailure, match="blocked itself"):
        GreedyPlacementPlanner(trap.workspace).plan(trap.kb, goal)
    p = PlacementPlanner(trap.workspace).plan(trap.kb, goal)
    _valid(trap, p, goal)
    assert p.stats is not None and p.stats.proven_optimal
    assert p.cost.actions == 5 == p.stats.solver.lower_bound
    put = {s.object_id: s for s in p.steps if s.action is Action.PUTDOWN}
    assert put[2].location == "on(5)" and put[2].support == 5  # stacked, clear of 1
    assert put[3].location is not None and put[3].location.startswith("cell(")


def test_restore_and_several_targets() -> None:
    trap = tables.greedy_trap()
    back = PlacementGoal.of(1, "give", restore=True)
    p = PlacementPlanner(trap.workspace).plan(trap.kb, back)
    _valid(trap, p, back)
    # 2 goes back home; 3 stood on the target, so its place left with it
    assert p.steps[-1].action is Action.PUTDOWN and p.steps[-1].location == "home(2)"
    scene = tables.growing_table(10)
    both = PlacementGoal.of([scene.target, 1], "give")
    q = PlacementPlanner(scene.workspace).plan(scene.kb, both)
    _valid(scene, q, both)
    assert sorted(s.object_id for s in q.steps if s.action is Action.GIVE) == sorted(
        {scene.target, 1})
    g = GreedyPlacementPlanner(scene.workspace).plan(scene.kb, both)
    _valid(scene, g, both)
    assert q.cost <= g.cost


def test_bad_input_gives_a_reason_not_a_plan(t1: tables.TableScene,
                                             table1_kb: KnowledgeBase) -> None:
    none = tables.no_space()
    with pytest.raises(NoFreeSpaceError, match=r"2 .*nowhere to go"):
        PlacementPlanner(none.workspace).plan(none.kb, PlacementGoal.of(1))
    stuck = tables.stuck_stack()
    with pytest.raises(NoFreeSpaceError, match=r"2 \('top'.*nowhere to go"):
        PlacementPlanner(stuck.workspace).plan(stuck.kb, PlacementGoal.of(1))
    with pytest.raises(NoFreeSpaceError):
        GreedyPlacementPlanner(stuck.workspace).plan(stuck.kb, PlacementGoal.of(1))
    far = Workspace(t1.table_x, t1.table_y, robot_xy=(-0.5, 0.0))
    with pytest.raises(UnreachableError, match=r"the target 3 .*outside its reach"):
        PlacementPlanner(far).plan(t1.kb, PlacementGoal.of(3))
    with pytest.raises(PlacementError, match=r"object 1 \('amsa'\) has none"):
        PlacementPlanner(t1.workspace).plan(table1_kb, PlacementGoal.of(3))
    with pytest.raises(PlacementError, match="one target"):
        PlacementGoal.of([1, 3], "hold")


def test_validator_rejects_blocking_collision_and_reach(t1: tables.TableScene,
                                                        t1_plan: PlacedPlan) -> None:
    steps = list(t1_plan.steps)
    first_put = next(i for i, s in enumerate(steps) if s.action is Action.PUTDOWN)
    s = steps[first_put]
    assert s.pose is not None

    def moved(pose: tuple[float, float, float]) -> PlacedPlan:
        new = PlacedStep(s.action, s.object_id, s.step, s.location, pose, None, 0)
        return PlacedPlan((*steps[:first_put], new, *steps[first_put + 1:]),
                          t1_plan.targets, t1_plan.goal, False)

    # at the front, right before the porridge: a later grasp is blocked (re-derived)
    front = moved((0.57, 0.0, s.pose[2]))
    bad = find_placed_violation(t1.kb, t1.workspace, front)
    assert bad is not None and bad.check == "blocked" and bad.index > first_put
    assert f"{s.object_id} is on or in front of" in bad.reason
    # on top of the amsa bottle's footprint: a collision
    clash = moved((0.88, 0.13, s.pose[2]))
    bad = find_placed_violation(t1.kb, t1.workspace, clash)
    assert bad is not None and bad.check == "collision"
    short = Workspace(t1.table_x, t1.table_y, reach_max_m=0.6)
    bad = find_placed_violation(t1.kb, short, t1_plan)
    assert bad is not None and bad.check == "reach"
    with pytest.raises(InvalidPlanError, match="reach violated"):
        check_placed_plan(t1.kb, short, t1_plan)


def test_limits_are_honoured() -> None:
    scene = tables.growing_table(20)
    goal = PlacementGoal.of(scene.target)
    with pytest.raises(MemoryLimitError, match=r"memory limit of 0.01 MiB"):
        PlacementPlanner(scene.workspace, PlannerConfig(memory_limit_mb=0.01)).plan(
            scene.kb, goal)
    try:
        p = PlacementPlanner(scene.workspace, PlannerConfig(time_limit_s=0.001)).plan(
            scene.kb, goal)
    except PlanningTimeoutError as err:
        assert "time limit of 0.001 s" in str(err)
    else:  # a plan found before the deadline but not proven optimal is still valid
        _valid(scene, p, goal)


def test_workspace_is_validated() -> None:
    with pytest.raises(PlanningError, match="table_x must have min < max"):
        Workspace((1.0, 0.5), (0.0, 1.0))
    with pytest.raises(PlanningError, match=r"reach_min_m .* smaller than reach_max_m"):
        Workspace((0.5, 1.0), (0.0, 1.0), reach_min_m=1.0, reach_max_m=0.5)
    with pytest.raises(PlanningError, match="cell_m must be a finite number"):
        Workspace((0.5, 1.0), (0.0, 1.0), cell_m=float("nan"))
    with pytest.raises(PlanningError, match="more than 10,000"):
        Workspace((0.0, 10.0), (0.0, 10.0), cell_m=0.05)


def test_json_form_is_deterministic(t1: tables.TableScene, t1_plan: PlacedPlan) -> None:
    again = PlacementPlanner(t1.workspace).plan(t1.kb, PlacementGoal.of(3))
    assert again == t1_plan
    a = json.dumps(t1_plan.to_json_dict(), sort_keys=True)
    assert a == json.dumps(again.to_json_dict(), sort_keys=True)
    data = t1_plan.to_json_dict()
    assert data["format"] == "kejia.placed_plan/1" and data["cost"]["actions"] == 7
    assert "timings" not in data and "timings" in t1_plan.to_json_dict(timings=True)
