"""Hard cases of the simulator's scenes, each object among them coming out as one object
of its own (mask IoU with the truth >= 0.5, paired one to one): objects that a nearer one
cuts in two, and stacks of three whose top the image's border cuts off."""

from __future__ import annotations

import pytest

from annotate.perception_scenes import SceneEvalParams, _scene, perceive_scene


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "k", "objects"), [
    # chocolate and porridge: two clusters each side of the water bottle; milk, acid milk
    # and orange juice: a stack of three, the juice's top out of the image
    (0, 2, ("chocolate", "porridge", "water", "milk", "acid milk", "orange juice")),
    (1, 6, ("noodles", "acid milk")),  # one cluster, cut by depth edges
    (1, 7, ("cereal", "noodles", "crackers")),  # a stack of three, the box's top cut off
])
def test_each_object_of_a_hard_case_is_one(seed: int, k: int, objects: tuple[str, ...],
                                           ) -> None:
    seen = perceive_scene(_scene(SceneEvalParams(seed=seed), k))
    names = {o.id: o.name for o in seen.gt.objects}
    by_gt = {names[g]: p for p, g in seen.to_gt.items()}
    for name in objects:
        assert name in by_gt, (name, sorted(by_gt))
    assert len({by_gt[n] for n in objects}) == len(objects)
