"""Ground-truth KBs of simulated scenes for the generator."""

from __future__ import annotations

import math

import pytest

from pipeline.kb import Relation
from recorder.samples import GroundTruthObject
from replay.errors import ReplayError
from replay.groundtruth import aabb_size, kb_from_ground_truth
from replay.scenes import scene_kb, simulated_kbs


def test_table1_scene_gives_the_table1_kb(table1_kb) -> None:
    from sim import load_scene

    kb = scene_kb(load_scene("table1"))
    assert [(o.id, o.name, o.categories) for o in kb.objects] == [
        (o.id, o.name, o.categories) for o in table1_kb.objects]
    for rel in Relation:
        assert kb.pairs(rel) == table1_kb.pairs(rel), rel


def test_simulated_kbs_are_deterministic_and_sized() -> None:
    a = list(simulated_kbs(4, seed=9, min_objects=3, max_objects=7))
    b = list(simulated_kbs(4, seed=9, min_objects=3, max_objects=7))
    assert a == b
    assert [s for s, _ in a] == [f"sim-9-{i:04d}" for i in range(4)]
    assert all(3 <= len(kb.objects) <= 7 for _, kb in a)
    assert all(o.position is not None for _, kb in a for o in kb.objects)
    assert a != list(simulated_kbs(4, seed=10, min_objects=3, max_objects=7))


def test_bad_request() -> None:
    with pytest.raises(ReplayError):
        list(simulated_kbs(1, min_objects=5, max_objects=2))


def test_a_scene_and_its_recorded_ground_truth_give_one_kb() -> None:
    from recorder.topics import SIM_GROUND_TRUTH
    from sim import load_scene, open_sim_source

    scene = load_scene("clutter")
    gt = open_sim_source(scene).sample(SIM_GROUND_TRUTH, 0)
    assert gt.objects == scene.ground_truth_objects()
    assert kb_from_ground_truth(gt) == scene_kb(scene)


def _gt(shape: str, size: tuple[float, float, float], rotation: tuple[float, ...]
        ) -> GroundTruthObject:
    return GroundTruthObject(1, "x", ("a",), shape, (0.0, 0.0, 0.0), rotation, size)


def test_ground_truth_boxes_under_yaw_and_tilt() -> None:
    s, c = math.sin(math.pi / 8), math.cos(math.pi / 8)  # 45 degrees about z
    box = aabb_size(_gt("box", (0.2, 0.1, 0.3), (0.0, 0.0, s, c)))
    assert box == pytest.approx((0.3 / math.sqrt(2), 0.3 / math.sqrt(2), 0.3))
    can = aabb_size(_gt("can", (0.06, 0.06, 0.12), (0.0, 0.0, s, c)))
    assert can == pytest.approx((0.06, 0.06, 0.12))  # an upright can, whatever its yaw
    lying = aabb_size(_gt("bottle", (0.06, 0.06, 0.2), (math.sqrt(0.5), 0.0, 0.0,
                                                         math.sqrt(0.5))))
    assert lying == pytest.approx((0.06, 0.2, 0.06))  # on its side along y
