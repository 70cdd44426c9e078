from __future__ import annotations

import numpy as np

from pipeline.perception.frame import PerceptionConfig
from pipeline.perception.split import (
    PartGuess,
    layer_heights,
    recognition_split,
    size_consistent,
)


def _box_surface(c, s, n, rng):
    return rng.uniform(np.asarray(c) - np.asarray(s) / 2, np.asarray(c) + np.asarray(s) / 2,
                       (n, 3))


def test_layers_of_a_narrow_box_on_a_wide_one() -> None:
    rng = np.random.default_rng(0)
    low = _box_surface((0, 0, 0.05), (0.2, 0.2, 0.1), 6000, rng)
    up = _box_surface((0, 0, 0.15), (0.08, 0.08, 0.1), 3000, rng)
    cuts = layer_heights(np.vstack([low, up]), PerceptionConfig(), 0.0, 0.03)
    assert cuts and abs(cuts[0] - 0.10) <= 0.011


def test_no_layers_in_one_box() -> None:
    rng = np.random.default_rng(0)
    pts = _box_surface((0, 0, 0.1), (0.1, 0.1, 0.2), 6000, rng)
    assert layer_heights(pts, PerceptionConfig(), 0.0, 0.03) == []


def test_size_filter() -> None:
    assert size_consistent((0.07, 0.08, 0.12), (0.075, 0.08, 0.12), 0.5)
    assert not size_consistent((0.08, 0.08, 0.23), (0.075, 0.08, 0.12), 0.5)
    assert not size_consistent((0.40, 0.08, 0.12), (0.075, 0.08, 0.12), 0.5)


def test_recognition_split_finds_the_cut_two_objects_explain() -> None:
    # a 0.23 m cluster: an 0.11 m can below a 0.12 m box
    def guess(z: float, upper: bool) -> PartGuess | None:
        if upper and z >= 0.105:
            return PartGuess("box", 20, 0.12)
        if not upper and z <= 0.115:
            return PartGuess("can", 15, 0.11)
        return None

    cut = recognition_split(0.0, 0.23, [0.12, 0.11, 0.3], [], guess,
                            min_part_height_m=0.03, tolerance=0.5)
    assert cut is not None and abs(cut[0] - 0.11) < 0.011
    assert (cut[1].name, cut[2].name) == ("box", "can")
    # the same object above and below is no stack
    assert recognition_split(0.0, 0.23, [0.12], [], lambda z, u: PartGuess("box", 9, 0.12),
                             min_part_height_m=0.03, tolerance=0.5) is None
