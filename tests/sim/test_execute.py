"""Executing plans in the simulator, checked by re-deriving the relations of the result."""

from __future__ import annotations

import pytest

from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.perception import build_kb
from pipeline.planning import BlockingGraph, Goal, plan
from sim import ObjectSpec, SceneSpec, TableSpec, load_scene
from sim.execute import ExecutionError, StagingConfig, apply_step, execute_plan
from sim.execute import SimState as State
from sim.world import footprints_overlap


def _kb(scene: SceneSpec) -> KnowledgeBase:
    """The KB perception would build from the scene's ground truth."""
    return build_kb([KBObject(r.id, r.name, tuple(r.spec.categories), tuple(r.position),
                              tuple(r.aabb_size())) for r in scene.resolved_objects()])


@pytest.fixture(scope="module")
def table1() -> SceneSpec:
    return load_scene("table1")


def test_clearing_steps_free_the_target(table1: SceneSpec, table1_kb: KnowledgeBase) -> None:
    kb = _kb(table1)
    assert {r: kb.pairs(r) for r in Relation} == {r: table1_kb.pairs(r) for r in Relation}
    result = plan(kb, 3)
    run = execute_plan(table1, result.actions)
    assert len(run.states) == len(result) + 1
    before_grasp = run.states[-2].scene  # everything cleared, 3 not yet grasped
    freed = _kb(before_grasp)
    assert freed.related(3, Relation.BEHIND) == set()  # nothing in front of 3
    assert freed.related(3, Relation.BELOW) == set()   # nothing on 3
    assert BlockingGraph.from_kb(freed).direct(3) == set()
    # the moved objects stand clear of everything: no front/behind/stacking relation
    for moved in (2, 6, 7):
        for rel in (Relation.FRONT, Relation.BEHIND, Relation.ABOVE, Relation.BELOW):
            assert freed.related(moved, rel) == set(), (moved, rel)
        assert before_grasp.object(moved).on is None
    # replanning on the new scene: the target is free now
    assert str(plan(freed, 3)) == "grasp(3,0)"
    final = run.final
    assert final.held is not None and final.held.id == 3
    assert 3 not in final.on_table and final.held_position is not None
    assert final.held_position[2] > max(r.top_z for r in before_grasp.resolved_objects()
                                        if r.id == 3) - 0.01


def test_hand_over_removes_the_target(table1: SceneSpec) -> None:
    result = plan(_kb(table1), 3, Goal.GIVE)
    run = execute_plan(table1, result.actions)
    final = run.final
    assert final.held is None
    assert [o.id for o in final.given] == [3]
    assert set(final.on_table) == {1, 2, 4, 5, 6, 7, 8}
    kept = _kb(final.scene)
    # untouched objects keep their relations to each other
    assert (1, 5) in kept.pairs(Relation.BEHIND) and (4, 8) in kept.pairs(Relation.BEHIND)
    moves = {s.object_id: s for s in run.steps if s.action == "putdown"}
    assert set(moves) == {2, 6, 7}
    assert all(s.after is not None and s.after[2] < table1.table.height + 0.2
               for s in moves.values())


def test_execution_is_deterministic(table1: SceneSpec) -> None:
    actions = plan(_kb(table1), 3).actions
    a = execute_plan(table1, actions)
    b = execute_plan(table1, actions)
    assert a == b


@pytest.mark.parametrize(("actions", "words"), [
    ([("grasp", 3)], "stand(s) on 3"),
    ([("grasp", 6), ("grasp", 7)], "already holds 6"),
    ([("putdown", 6)], "holds nothing, not 6"),
    ([("grasp", 6), ("give", 7)], "holds 6, not 7"),
    ([("grasp", 99)], "not on the table"),
    ([("push", 6)], "unknown action"),
])
def test_impossible_steps_are_refused(table1: SceneSpec, actions: list[tuple[str, int]],
                                      words: str) -> None:
    with pytest.raises(ExecutionError, match="step") as info:
        execute_plan(table1, actions)
    assert words in str(info.value)


def test_full_sides_fall_back_to_a_free_grid_spot() -> None:
    table = TableSpec(center=(0.8, 0.0), size=(0.6, 0.3))
    objs = [ObjectSpec(i, f"box {i}", ("box",), "box", (0.08, 0.08, 0.1), (0.6 + 0.1 * k, y))
            for i, (k, y) in enumerate([(0, -0.1), (0, 0.0), (0, 0.1), (1, -0.1)], start=1)]
    scene = SceneSpec("full", tuple(objs), table=table)
    state, step = apply_step(State(scene), "grasp", 4)
    state, step = apply_step(state, "putdown", 4, 1, StagingConfig())
    assert step.after is not None
    placed = state.scene.object(4)
    assert placed.on is None
    # the first collision-free spot of the scan: just behind the row at x = 0.6, at the
    # left edge (the scene validated it: on the table, overlapping nothing)
    assert placed.position[0] == pytest.approx(0.68, abs=0.011)
    assert placed.position[1] == pytest.approx(0.10)
    assert not any(footprints_overlap(placed, o) for o in state.scene.objects if o.id != 4)
    with pytest.raises(ExecutionError, match="no free spot"):
        crowded = SceneSpec("crowded", tuple(objs[:3]), table=TableSpec(
            center=(0.6, 0.0), size=(0.1, 0.3), leg_size=0.02, leg_inset=0.0))
        held = State(crowded, held=objs[3])
        apply_step(held, "putdown", 4)
