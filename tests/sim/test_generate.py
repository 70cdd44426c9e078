"""Random scenes: valid, deterministic, with rows, stacks and occlusions."""

from __future__ import annotations

import pytest

from pipeline.kb import KBObject, Relation
from pipeline.perception.relations import build_kb
from sim import SceneError, SceneSpec, TableSpec, load_scene
from sim.generate import GeneratorParams, random_scene
from sim.objects import CATALOGUE, Shape

SEEDS = range(12)


def _kb(scene: SceneSpec):
    return build_kb(KBObject(r.id, r.name, r.spec.categories, r.position, r.aabb_size())
                    for r in scene.resolved_objects())


@pytest.mark.parametrize("n", [0, 1, 8, 25, 40])
def test_valid_and_deterministic(n: int) -> None:
    for seed in SEEDS:
        scene = random_scene(seed, n)
        assert isinstance(scene, SceneSpec)  # constructing it validated it
        assert scene.ids == tuple(range(1, n + 1))
        assert scene == random_scene(seed, n)
        assert scene.dumps() == random_scene(seed, n).dumps()
        assert load_scene(scene.dumps()) == scene
        if n <= len(CATALOGUE):
            assert len({o.name for o in scene.objects}) == n  # no duplicates needed


def test_many_seeds_fit_the_default_table() -> None:
    for seed in range(60):
        for n in (12, 20):
            scene = random_scene(seed, n)
            assert len(scene.objects) == n
            if n <= 12:
                assert scene.table == TableSpec()


def test_seeds_give_different_scenes() -> None:
    scenes = {random_scene(seed, 8).dumps() for seed in SEEDS}
    assert len(scenes) == len(SEEDS)


def test_stacks_rows_and_occlusions_occur() -> None:
    stacks = fronts = lefts = 0
    for seed in range(20):
        scene = random_scene(seed, 12)
        kb = _kb(scene)
        for o in scene.objects:
            if o.on is not None:
                stacks += 1
                assert scene.object(o.on).shape is not Shape.BOTTLE
                assert (o.id, o.on) in kb.pairs(Relation.ABOVE)
        fronts += len(kb.pairs(Relation.FRONT))
        lefts += len(kb.pairs(Relation.LEFT))
    assert stacks >= 5 and fronts >= 20 and lefts >= 20


def test_params_control_the_layout() -> None:
    flat = random_scene(4, 10, params=GeneratorParams(stack_probability=0.0, rows=1))
    assert all(o.on is None for o in flat.objects)
    xs = [o.position[0] for o in flat.objects]
    assert max(xs) - min(xs) <= 2 * GeneratorParams().row_jitter + 1e-9
    stacked = random_scene(4, 10, params=GeneratorParams(stack_probability=1.0, max_stack=2))
    assert any(o.on is not None for o in stacked.objects)
    for o in stacked.objects:  # max_stack=2: nothing stands on a stacked object
        if o.on is not None:
            assert stacked.object(o.on).on is None
    square = random_scene(4, 6, params=GeneratorParams(yaw_jitter=0.0))
    assert all(o.yaw == 0.0 for o in square.objects)


def test_many_objects_get_a_larger_table() -> None:
    scene = random_scene(2, 150)
    assert len(scene.objects) == 150
    assert scene.table.size[1] > TableSpec().size[1]
    # the table still starts where the robot expects it
    assert scene.table.x_range[0] == pytest.approx(TableSpec().x_range[0])


def test_too_many_objects_for_a_given_table() -> None:
    with pytest.raises(SceneError, match="cannot fit object"):
        random_scene(0, 60, table=TableSpec(size=(0.3, 0.4)))


@pytest.mark.parametrize(("args", "message"), [
    ((-1, 3), "seed must be"), ((0, -2), "n_objects must be"), ((0, 1.5), "n_objects must be"),
])
def test_bad_arguments(args: tuple, message: str) -> None:
    with pytest.raises(SceneError, match=message):
        random_scene(*args)


def test_bad_params() -> None:
    with pytest.raises(SceneError, match="stack_probability"):
        GeneratorParams(stack_probability=2.0)
    with pytest.raises(SceneError, match="rows"):
        GeneratorParams(rows=0)
