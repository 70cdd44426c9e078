"""Executing placement plans in the simulator, checked by re-deriving the relations."""

from __future__ import annotations

import pytest

from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.perception import build_kb
from pipeline.planning import BlockingGraph, PlacementGoal, PlacementPlanner
from sim import ObjectSpec, SceneSpec, TableSpec, load_scene
from sim.execute_placed import ArmReach, ExecutionError, execute_placed_plan
from tests.pipeline.planning import tables


def _kb(scene: SceneSpec) -> KnowledgeBase:
    return build_kb([KBObject(r.id, r.name, tuple(r.spec.categories), tuple(r.position),
                              tuple(r.aabb_size())) for r in scene.resolved_objects()])


def _scene(t: tables.TableScene) -> SceneSpec:
    (x0, x1), (y0, y1) = t.table_x, t.table_y
    table = TableSpec(center=((x0 + x1) / 2, (y0 + y1) / 2), size=(x1 - x0, y1 - y0),
                      height=tables.TABLE_Z, leg_size=0.03, leg_inset=0.0)
    objs = tuple(ObjectSpec(i.id, i.name, (i.shape,), i.shape, i.size, i.xy, on=i.on)
                 for i in t.items)
    return SceneSpec(t.family.replace(" ", "-"), objs, table=table)


def _cleared(run_scene: SceneSpec, target: int) -> None:
    assert BlockingGraph.from_kb(_kb(run_scene)).direct(target) == set()


def test_table1_placement_plan_runs_and_frees_the_porridge() -> None:
    scene = load_scene("table1")
    t = tables.table1()
    assert {r: _kb(scene).pairs(r) for r in Relation} == {r: t.kb.pairs(r) for r in Relation}
    p = PlacementPlanner(t.workspace).plan(_kb(scene), PlacementGoal.of(3))
    run = execute_placed_plan(scene, p.poses)
    before = run.states[-2].scene
    _cleared(before, 3)
    for s in run.steps:
        if s.action == "putdown":  # where the planner said
            want = next(x for x in p.steps if x.step == s.step).pose
            assert want is not None and s.after == pytest.approx(want, abs=1e-6)
    assert run.final.held is not None and run.final.held.id == 3


def test_greedy_trap_plan_runs_with_its_stacking() -> None:
    trap = tables.greedy_trap()
    scene = _scene(trap)
    kb = _kb(scene)
    assert {r: kb.pairs(r) for r in Relation} == {r: trap.kb.pairs(r) for r in Relation}
    p = PlacementPlanner(trap.workspace).plan(kb, PlacementGoal.of(1))
    run = execute_placed_plan(scene, p.poses)
    before = run.states[-2].scene
    assert before.object(2).on == 5           # the small box stands on 5
    _cleared(before, 1)
    derived = _kb(before)
    assert (2, 5) in derived.pairs(Relation.ABOVE)


def test_restore_puts_everything_back() -> None:
    trap = tables.greedy_trap()
    scene = _scene(trap)
    p = PlacementPlanner(trap.workspace).plan(trap.kb, PlacementGoal.of(1, "give",
                                                                        restore=True))
    run = execute_placed_plan(scene, p.poses)
    final = run.final.scene
    assert [o.id for o in run.final.given] == [1]
    for o in scene.objects:
        if o.id in (1, 3):  # the target, and what stood on it
            continue
        assert final.object(o.id).position == pytest.approx(o.position, abs=1e-9)


def test_out_of_reach_and_colliding_put_downs_are_refused() -> None:
    trap = tables.greedy_trap()
    scene = _scene(trap)
    p = PlacementPlanner(trap.workspace).plan(trap.kb, PlacementGoal.of(1))
    with pytest.raises(ExecutionError, match="outside the arm's reach"):
        execute_placed_plan(scene, p.poses, ArmReach(max_m=0.55))
    steps = list(p.poses)
    action, oid, pose, _ = steps[1]
    assert action == "putdown" and pose is not None
    steps[1] = (action, oid, (0.69, -0.12, pose[2]), None)  # onto 4's footprint
    with pytest.raises(ExecutionError, match="not valid"):
        execute_placed_plan(scene, steps)
