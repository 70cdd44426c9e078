"""Objects that a nearer one cuts in two, in the simulator's scenes: each comes out as
one object (its mask IoU with the truth >= 0.5), and the occluder stays apart."""

from __future__ import annotations

import pytest

from annotate.perception_scenes import SceneEvalParams, _scene, perceive_scene


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "k", "hidden", "occluder"), [
    (0, 2, ("chocolate", "porridge"), "water"),  # two clusters, each side of a bottle
    (1, 6, ("noodles",), "acid milk"),  # one cluster, cut by depth edges
])
def test_an_object_cut_by_a_nearer_one_is_one(seed: int, k: int, hidden: tuple[str, ...],
                                              occluder: str) -> None:
    seen = perceive_scene(_scene(SceneEvalParams(seed=seed), k))
    names = {o.id: o.name for o in seen.gt.objects}
    paired = {names[g] for g in seen.to_gt.values()}
    for name in (*hidden, occluder):
        assert name in paired, (name, sorted(paired))
    # no perceived object spans the occluder and a hidden one
    by_gt = {names[g]: p for p, g in seen.to_gt.items()}
    assert len({by_gt[n] for n in (*hidden, occluder)}) == len(hidden) + 1
