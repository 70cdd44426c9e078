"""Perception on random simulated scenes against their ground truth (``_simeval``)."""

from __future__ import annotations

import pytest

from pipeline.perception.perceiver import perceive
from tests.pipeline.perception._simeval import scene_bundle, score, totals


@pytest.mark.slow
def test_random_scenes_segmentation_and_relations() -> None:
    scores = []
    for seed, n in ((11, 4), (23, 9), (37, 15)):
        bundle, gt = scene_bundle(seed, n, hires=False)
        scores.append(score(perceive(bundle), gt))
    t = totals(scores)
    assert t["isolated"] >= 10
    assert t["recall"] >= 0.95, t
    assert t["phantoms"] == 0, t
    assert t["relation_f1"] >= 0.99, t
