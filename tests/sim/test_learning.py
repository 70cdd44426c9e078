"""Learning instances: deterministic, independent of each other, with the object's mask."""

from __future__ import annotations

import numpy as np
import pytest

from sim.errors import SimError
from sim.learning import LearningParams, learning_instances
from sim.objects import CATALOGUE

# small, fast views (a short focal length keeps the images small)
FAST = dict(focal_px=(300.0, 400.0), distance_m=(0.8, 1.0))


@pytest.mark.slow
def test_instances_are_deterministic_and_independent() -> None:
    p = LearningParams(instances_per_object=3, seed=4, **FAST)  # type: ignore[arg-type]
    a = list(learning_instances(["coke", "pretz"], p))
    b = list(learning_instances(["pretz"], p))
    assert [i.name for i in a] == ["coke"] * 3 + ["pretz"] * 3
    for x, y in zip(a[3:], b, strict=True):  # the same views whatever else is rendered
        assert np.array_equal(x.image, y.image) and np.array_equal(x.mask, y.mask)
        assert x.azimuth_deg == y.azimuth_deg
    other = list(learning_instances(["pretz"], LearningParams(instances_per_object=3, seed=5,
                                                              **FAST)))  # type: ignore[arg-type]
    assert not np.array_equal(other[0].image, b[0].image)


@pytest.mark.slow
def test_instances_show_the_object() -> None:
    p = LearningParams(instances_per_object=4, seed=0, **FAST)  # type: ignore[arg-type]
    views = list(learning_instances(["mushroom sauce"], p))
    m = CATALOGUE["mushroom sauce"]
    azimuths = sorted(v.azimuth_deg for v in views)
    for k, az in enumerate(azimuths):  # stratified all around the object
        assert 90 * k <= az < 90 * (k + 1)
    for v in views:
        assert v.image.dtype == np.uint8 and v.image.shape[:2] == v.mask.shape
        assert v.categories == m.categories and v.size_m == m.size and v.shape == "can"
        # the object fills the view, with a background margin all around
        assert 0.2 < v.mask.mean() < 0.9
        assert not v.mask[0].any() and not v.mask[-1].any()
        assert not v.mask[:, 0].any() and not v.mask[:, -1].any()
        lo, hi = p.elevation_deg
        assert lo <= v.elevation_deg <= hi


@pytest.mark.parametrize("bad", [dict(instances_per_object=0), dict(seed=-1),
                                 dict(distance_m=(1.0, 0.5)), dict(elevation_deg=(0.0, 95.0))])
def test_bad_parameters_are_refused(bad: dict) -> None:  # type: ignore[type-arg]
    with pytest.raises(SimError):
        LearningParams(**bad)
