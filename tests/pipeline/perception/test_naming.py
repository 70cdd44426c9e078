"""The recognition view's hole closing (``naming._close_holes``) against the plain
whole-image version it replaces: the same labels and heights, bit for bit."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pipeline.perception.naming import _close_holes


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
