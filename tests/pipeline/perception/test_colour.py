"""Colour histograms of regions (pipeline.perception.colour)."""

from __future__ import annotations

import cv2
import numpy as np

from pipeline.perception.colour import (
    COLOUR_BINS,
    GREY_BINS,
    HUE_BINS,
    SATURATION_BINS,
    bhattacharyya,
    colour_histogram,
)


def _solid(rgb: tuple[int, int, int], shape: tuple[int, int] = (20, 30)) -> np.ndarray:
    return np.tile(np.array(rgb, np.uint8), (*shape, 1))


def test_a_histogram_sums_to_one_and_counts_only_the_mask() -> None:
    img = _solid((200, 30, 30))
    img[:, 15:] = (30, 30, 200)  # right half blue
    mask = np.zeros(img.shape[:2], bool)
    mask[:, :15] = True
    h = colour_histogram(img, mask)
    assert h.shape == (COLOUR_BINS,) and h.dtype == np.float32
    assert abs(float(h.sum()) - 1.0) < 1e-4
    assert np.count_nonzero(h) == 1  # red only: the blue half is outside the mask
    whole = colour_histogram(img)
    assert np.count_nonzero(whole) == 2 and abs(float(whole.max()) - 0.5) < 1e-4


def test_hue_bins_follow_the_colour_and_greys_go_by_brightness() -> None:
    red, green = colour_histogram(_solid((220, 20, 20))), colour_histogram(_solid((20, 220, 20)))
    assert int(np.argmax(red)) // SATURATION_BINS == 0
    assert int(np.argmax(green)) // SATURATION_BINS == HUE_BINS // 3  # 120 degrees
    dark, light = colour_histogram(_solid((20, 20, 20))), colour_histogram(_solid((230, 230, 230)))
    grey0 = HUE_BINS * SATURATION_BINS
    assert int(np.argmax(dark)) == grey0 and int(np.argmax(light)) == grey0 + GREY_BINS - 1


def test_a_dimmer_light_keeps_the_hue_and_saturation_bins() -> None:
    rng = np.random.default_rng(0)
    hsv = np.stack([rng.integers(0, 180, (40, 40)), rng.integers(80, 256, (40, 40)),
                    np.full((40, 40), 200)], axis=-1).astype(np.uint8)
    img = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)
    dim = (img.astype(np.float64) * 0.6).round().astype(np.uint8)
    a, b = colour_histogram(img), colour_histogram(dim)
    assert float(bhattacharyya(a, b[None])[0]) > 0.95


def test_bhattacharyya_is_one_for_equal_and_zero_for_disjoint_histograms() -> None:
    red, blue = colour_histogram(_solid((220, 20, 20))), colour_histogram(_solid((20, 20, 220)))
    bc = bhattacharyya(red, np.stack([red, blue]))
    assert abs(bc[0] - 1.0) < 1e-4 and bc[1] == 0.0


def test_empty_masks_and_grey_level_images_give_zeros() -> None:
    img = _solid((100, 150, 200))
    assert not colour_histogram(img, np.zeros(img.shape[:2], bool)).any()
    assert not colour_histogram(img[..., 0]).any()
