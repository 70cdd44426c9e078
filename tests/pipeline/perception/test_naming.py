"""The recognition view's hole closing (``naming._close_holes``) against the plain
whole-image version it replaces: the same labels and heights, bit for bit."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pipeline.perception.naming import _close_holes, unseen_hull


def _reference(labels: np.ndarray, zimg: np.ndarray | None, n: int, size: int) -> np.ndarray:
    kernel = np.ones((size, size), np.uint8)
    out = labels.copy()
    for k in range(1, n + 1):
        m = (labels == k).astype(np.uint8)
        if not m.any():
            continue
        closed = cv2.morphologyEx(m, cv2.MORPH_CLOSE, kernel).astype(bool)
        new = closed & (out == 0)
        out[new] = k
        if zimg is not None and new.any():
            zk = np.where(m.astype(bool), zimg, -np.inf).astype(np.float32)
            zimg[new] = cv2.dilate(zk, kernel)[new]
    return out


def _scene(rng: np.random.Generator, h: int, w: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    labels = np.zeros((h, w), np.uint16)
    for k in range(1, n + 1):  # blobs with holes, some at the image's edges, some touching
        cy, cx = rng.integers(-5, h + 5), rng.integers(-5, w + 5)
        ry, rx = rng.integers(2, 25), rng.integers(2, 25)
        yy, xx = np.ogrid[:h, :w]
        blob = ((yy - cy) / ry) ** 2 + ((xx - cx) / rx) ** 2 <= 1
        labels[blob & (rng.random((h, w)) > 0.3)] = k
    zimg = rng.random((h, w)).astype(np.float32)
    zimg[labels == 0] = np.nan
    return labels, zimg


@pytest.mark.parametrize("seed", range(12))
def test_hole_closing_in_each_regions_box_equals_the_whole_image_version(seed: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(20, 120)), int(rng.integers(20, 160))
    n = int(rng.integers(1, 9))
    size = int(rng.choice([3, 5, 7, 9, 13]))
    labels, zimg = _scene(rng, h, w, n)
    want_z, got_z = zimg.copy(), zimg.copy()
    want = _reference(labels, want_z, n + 1, size)  # one label more than exists: skipped
    got = _close_holes(labels, got_z, n + 1, size)
    assert np.array_equal(got, want)
    assert np.array_equal(got_z, want_z, equal_nan=True)
    assert np.array_equal(_close_holes(labels, None, n, size), _reference(labels, None, n, size))


def test_unseen_hull_takes_the_unlabelled_pixels_inside_the_outline_only() -> None:
    """A can seen by the 1394 camera as an L of Kinect-seen pixels (the rest hidden from
    the Kinect by a box in front): the hull gives back the unlabelled pixels inside the
    L's outline, never another region's pixels nor anything outside the outline."""
    labels = np.zeros((60, 60), np.uint16)
    labels[10:50, 40:45] = 1  # the can's right edge, seen by both cameras
    labels[10:15, 10:45] = 1  # its top rim
    labels[30:60, 0:25] = 2  # the box in front, which the 1394 sees over the can's corner
    seen = unseen_hull(labels, 1, 8)
    own = labels == 1
    assert np.all(seen[own])
    assert not np.any(seen & (labels == 2))
    assert seen[20, 30] and seen[25, 20]  # the label the Kinect did not see
    assert not seen[5, 30] and not seen[55, 50] and not seen[20, 50]  # outside the outline
    assert np.array_equal(unseen_hull(labels, 3, 8), labels == 3)  # an empty region


def test_a_part_is_recognised_on_the_kinect_image(table1_bundles, library, table1_kb) -> None:
    """The second view of a stack's part (``naming._kinect_part``): on the sample's first
    frame, the Kinect image names three regions as the sample's KB does (the ice tea
    stack's region by its top); without a 1394 image there is no second view."""
    import dataclasses

    from pipeline.perception.frame import PerceptionConfig
    from pipeline.perception.naming import _kinect_part
    from pipeline.perception.stages import prepare, segments

    def context(bundle):  # type: ignore[no-untyped-def]
        ctx = prepare(bundle, PerceptionConfig(), [], {})
        ctx.library = library
        return ctx

    ctx = context(table1_bundles[0])
    named = [r.name for r in (_kinect_part(ctx, s) for s in segments(ctx)[:3])
             if r is not None and r.name is not None]
    truth = {o.name for o in table1_kb.objects}
    assert len(named) == 3 and set(named) <= truth
    bare = context(dataclasses.replace(table1_bundles[0], hires=None))
    assert _kinect_part(bare, segments(bare)[0]) is None
