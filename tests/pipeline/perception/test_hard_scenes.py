"""Hard cases of the simulator's scenes, each object among them coming out as one object
of its own (mask IoU with the truth >= 0.5, paired one to one) and no perceived object
left unpaired: objects that a nearer one cuts in two, stacks of three whose top the
image's border cuts off, a can's lid behind its rim, a bottle on a wider lying box."""

from __future__ import annotations

import pytest

from annotate.perception_scenes import SceneEvalParams, _scene, perceive_scene


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "k", "objects"), [
    # chocolate and porridge: two clusters each side of the water bottle; milk, acid milk
    # and orange juice: a stack of three, the juice's top out of the image
    (0, 2, ("chocolate", "porridge", "water", "milk", "acid milk", "orange juice")),
    # one cluster, cut by depth edges; the mushroom sauce can's lid, split off its side
    # by the rim's depth edge, is its top face
    (1, 6, ("noodles", "acid milk", "mushroom sauce")),
    # a stack of three, the box's top cut off; a beer on a lying pretz box wider than it
    # on one side: the box's front runs on under the beer, no cut side by side
    (1, 7, ("cereal", "noodles", "crackers", "beer", "pretz")),
])
def test_each_object_of_a_hard_case_is_one(seed: int, k: int, objects: tuple[str, ...],
                                           ) -> None:
    seen = perceive_scene(_scene(SceneEvalParams(seed=seed), k))
    names = {o.id: o.name for o in seen.gt.objects}
    by_gt = {names[g]: p for p, g in seen.to_gt.items()}
    for name in objects:
        assert name in by_gt, (name, sorted(by_gt))
    assert len({by_gt[n] for n in objects}) == len(objects)
    # and no part of an object is an object of its own beside it
    assert all(o.id in seen.to_gt for o in seen.frame.objects), [
        (o.id, o.points, o.split_by) for o in seen.frame.objects if o.id not in seen.to_gt]
