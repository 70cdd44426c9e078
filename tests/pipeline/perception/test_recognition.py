"""Recognition of rendered learning instances against a small library built in the test."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.perception.features import FeatureConfig, extract_features
from pipeline.perception.library import LibraryEntry, LibraryError, ObjectLibrary
from pipeline.perception.recognition import (
    Recognition,
    RecognitionConfig,
    recognize,
    size_check,
)
from sim.learning import LearningParams, learning_instances

KNOWN = ("ice tea", "porridge", "pretz", "amsa")
UNKNOWN = ("cereal", "coke")


# views somewhat smaller than the defaults' (quicker to render)
VIEW = dict(focal_px=(600.0, 750.0), distance_m=(0.6, 0.9))


@pytest.fixture(scope="module")
def library() -> ObjectLibrary:
    views = learning_instances(KNOWN, LearningParams(instances_per_object=8, seed=0,
                                                     **VIEW))  # type: ignore[arg-type]
    return ObjectLibrary.build(views)


@pytest.fixture(scope="module")
def queries() -> list:  # type: ignore[type-arg]
    # other poses, lights and noise than the library's (another seed)
    params = LearningParams(instances_per_object=3, seed=11, **VIEW)  # type: ignore[arg-type]
    return list(learning_instances(KNOWN + UNKNOWN, params))


@pytest.mark.slow
def test_library_holds_the_objects(library: ObjectLibrary) -> None:
    assert library.names == KNOWN
    assert library.view_count == 32
    assert library.entry("porridge").categories == ("food", "can")
    assert library.entry("pretz").size_m == (0.05, 0.10, 0.16)
    with pytest.raises(LibraryError, match="no object 'water'"):
        library.entry("water")


@pytest.mark.slow
def test_rendered_instances_are_recognised(library: ObjectLibrary, queries: list) -> None:  # type: ignore[type-arg]
    known = [q for q in queries if q.name in KNOWN]
    results = [recognize(library, q.image, q.mask, q.size_m) for q in known]
    wrong = [(q.name, r.name) for q, r in zip(known, results, strict=True)
             if r.name is not None and r.name != q.name]
    right = sum(r.name == q.name for q, r in zip(known, results, strict=True))
    assert not wrong
    assert right >= len(known) - 1, [(q.name, r.rejected) for q, r in
                                     zip(known, results, strict=True) if r.name != q.name]
    for q, r in zip(known, results, strict=True):
        if r.name == q.name:
            assert r.score >= RecognitionConfig().min_inliers
            assert r.categories == library.entry(q.name).categories
            assert r.rejected is None and r.score > r.runner_up_score


@pytest.mark.slow
def test_unknown_objects_stay_unknown(library: ObjectLibrary, queries: list) -> None:  # type: ignore[type-arg]
    for q in (q for q in queries if q.name in UNKNOWN):
        r = recognize(library, q.image, q.mask, None)
        assert r.name is None, (q.name, r)
        assert r.categories == ()
        assert r.rejected


@pytest.mark.slow
def test_size_filter_drops_a_wrong_size_match(library: ObjectLibrary, queries: list) -> None:  # type: ignore[type-arg]
    q = next(q for q in queries if q.name == "ice tea")
    assert recognize(library, q.image, q.mask, (0.075, 0.08, 0.12)).name == "ice tea"
    r = recognize(library, q.image, q.mask, (0.07, 0.19, 0.27))  # a cereal box's size
    assert r.name is None and r.candidate == "ice tea"
    assert r.rejected is not None and r.rejected.startswith("size:")
    assert r.score >= RecognitionConfig().min_inliers


@pytest.mark.slow
def test_an_empty_region_is_unknown(library: ObjectLibrary, queries: list) -> None:  # type: ignore[type-arg]
    q = queries[0]
    r = recognize(library, q.image, np.zeros(q.mask.shape, bool))
    assert r == Recognition(None, (), 0.0, None, 0.0, "no features in the region")


def test_size_check_bounds() -> None:
    e = LibraryEntry("box", ("thing",), (0.05, 0.10, 0.20), "box")
    cfg = RecognitionConfig(size_tolerance=0.5, size_slack_m=0.02)
    assert size_check(e, (0.05, 0.1, 0.2), cfg) is None
    assert size_check(e, (0.2, 0.1, 0.05), cfg) is None  # lying down: same largest extent
    assert size_check(e, (0.09, 0.09, 0.09), cfg) is None  # half hidden: 0.09 >= 0.08
    assert size_check(e, (0.05, 0.05, 0.07), cfg) is not None  # too small
    assert size_check(e, (0.1, 0.1, 0.33), cfg) is not None  # too large: > 0.32
    assert "outside" in (size_check(e, (0.1, 0.1, float("nan")), cfg) or "")


@pytest.mark.slow
def test_features_are_deterministic_and_inside_the_mask(queries: list) -> None:  # type: ignore[type-arg]
    q = queries[1]
    a, b = extract_features(q.image, q.mask), extract_features(q.image, q.mask)
    assert np.array_equal(a.descriptors, b.descriptors) and np.array_equal(a.points, b.points)
    assert a.descriptors.dtype == np.uint8 and a.descriptors.shape[1] == 128
    xy = np.rint(a.points).astype(int)
    assert q.mask[xy[:, 1], xy[:, 0]].all()
    assert np.all(np.diff(a.responses) <= 0)  # strongest first
    top = extract_features(q.image, q.mask, FeatureConfig(max_features=10))
    assert np.array_equal(top.descriptors, a.descriptors[:10])


def test_config_is_validated() -> None:
    with pytest.raises(LibraryError):
        RecognitionConfig(ratio=1.5)
    with pytest.raises(LibraryError):
        RecognitionConfig(min_inliers=2)


@pytest.mark.slow
def test_pose_verification_with_the_camera(library: ObjectLibrary, queries: list) -> None:  # type: ignore[type-arg]
    # the rendered views carry their object points: the library verifies by 3D pose
    assert np.isfinite(library.object_points).all(axis=1).mean() > 0.9
    known = [q for q in queries if q.name in KNOWN]
    with_pose = [recognize(library, q.image, q.mask, q.size_m, camera=q.camera) for q in known]
    planar = [recognize(library, q.image, q.mask, q.size_m) for q in known]
    for q, a, b in zip(known, with_pose, planar, strict=True):
        assert a.name in (q.name, None), (q.name, a)
        assert a.score >= b.score  # the pose is tried beside the homographies
    # the cylinders (porridge, amsa) gain verified matches from a pose on average
    curved = [(a.score, b.score) for q, a, b in zip(known, with_pose, planar, strict=True)
              if q.shape != "box"]
    assert sum(a for a, _ in curved) > sum(b for _, b in curved)
    assert sum(a.name == q.name for q, a in zip(known, with_pose, strict=True)) >= \
        sum(b.name == q.name for q, b in zip(known, planar, strict=True))
    for q in (q for q in queries if q.name in UNKNOWN):
        assert recognize(library, q.image, q.mask, None, camera=q.camera).name is None
    # the same query gives the same verified matches (RANSAC is seeded)
    q = next(q for q, a in zip(known, with_pose, strict=True) if a.name == q.name)
    again = recognize(library, q.image, q.mask, q.size_m, camera=tuple(q.camera))
    assert again == with_pose[known.index(q)]


def test_features_do_not_depend_on_opencvs_threads() -> None:
    import cv2

    rng = np.random.default_rng(4)
    img = (rng.random((90, 120)) * 255).astype(np.uint8)
    img = cv2.GaussianBlur(cv2.resize(img, (240, 180)), (0, 0), 1.5)
    threads = cv2.getNumThreads()
    try:
        cv2.setNumThreads(1)
        one = extract_features(img)
        cv2.setNumThreads(max(2, threads))
        many = extract_features(img)
    finally:
        cv2.setNumThreads(threads)
    assert len(one) > 20
    assert np.array_equal(one.descriptors, many.descriptors)
    assert np.array_equal(one.points, many.points)
