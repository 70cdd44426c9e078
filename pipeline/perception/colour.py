"""Colour histograms of object regions: a second cue that can only confirm a name.

Recognition names an object from local features verified by geometry
(:mod:`pipeline.perception.recognition`). When that evidence is weak (a far, small or
plain label gives only a few verified matches), the region's colours can confirm the
candidate, never name it alone: the candidate must also be the library object whose
learning views' colours are nearest to the region's (``docs/recognition.md``).

The histogram (colour indexing, Swain and Ballard 1991) is over hue and saturation, which
a change of the light's brightness leaves nearly alone: OpenCV's 8-bit HSV, hue in
:data:`HUE_BINS` bins of 20 degrees, saturation from :data:`MIN_SATURATION` to 1 in
:data:`SATURATION_BINS` bins; pixels less saturated than that have no reliable hue (greys,
white, black) and go to :data:`GREY_BINS` bins of brightness instead. The bins are coarse
so that blur, noise and the light move few pixels across them. Histograms are normalised
to sum 1 and rounded to multiples of 1/65535 (the library's stored precision, so that a
loaded library equals the built one). Two histograms are compared by the Bhattacharyya
coefficient ``sum(sqrt(p q))``: 1 for equal ones, 0 for disjoint ones.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = [
    "COLOUR_BINS",
    "COLOUR_SCALE",
    "GREY_BINS",
    "HUE_BINS",
    "MIN_SATURATION",
    "SATURATION_BINS",
    "bhattacharyya",
    "colour_histogram",
    "hsv_histogram",
    "to_hsv",
]

HUE_BINS = 18
"""Hue bins of 20 degrees."""
SATURATION_BINS = 4
"""Saturation bins over [MIN_SATURATION, 1]."""
GREY_BINS = 4
"""Brightness bins for the pixels without a reliable hue."""
MIN_SATURATION = 0.2
"""Pixels less saturated than this (a fraction of full saturation) count by brightness."""
COLOUR_BINS = HUE_BINS * SATURATION_BINS + GREY_BINS
COLOUR_SCALE = 65535
"""Histograms are stored as multiples of ``1 / COLOUR_SCALE`` (uint16)."""


def colour_histogram(image: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """The normalised ``(COLOUR_BINS,)`` float32 histogram of the ``mask`` pixels (``(H, W)``
    bool; ``None``: all) of ``image`` (``(H, W, 3)`` uint8 RGB); all zeros for an empty
    mask or a grey-level image."""
    return hsv_histogram(to_hsv(image), mask)


def to_hsv(image: np.ndarray) -> np.ndarray | None:
    """``image`` (``(H, W, 3)`` RGB) in OpenCV's 8-bit HSV, or ``None`` for a grey-level
    image: the conversion :func:`hsv_histogram` reads, made once for many masks."""
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3:
        return None
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    return cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2HSV)


def hsv_histogram(hsv: np.ndarray | None, mask: np.ndarray | None = None) -> np.ndarray:
    """:func:`colour_histogram` of an image already converted by :func:`to_hsv`."""
    out = np.zeros(COLOUR_BINS, np.float64)
    if hsv is None:
        return out.astype(np.float32)
    px = hsv.reshape(-1, 3) if mask is None else hsv[np.asarray(mask, dtype=bool)]
    if len(px) == 0:
        return out.astype(np.float32)
    h = px[:, 0].astype(np.int64)  # OpenCV's 8-bit hue: 0-179, 2 degrees per unit
    s = px[:, 1].astype(np.int64)
    v = px[:, 2].astype(np.int64)
    s_min = round(MIN_SATURATION * 255)
    hued = s >= s_min
    hb = np.minimum(h[hued] * HUE_BINS // 180, HUE_BINS - 1)
    sb = np.minimum((s[hued] - s_min) * SATURATION_BINS // (256 - s_min), SATURATION_BINS - 1)
    gb = np.minimum(v[~hued] * GREY_BINS // 256, GREY_BINS - 1)
    codes = np.concatenate([hb * SATURATION_BINS + sb, HUE_BINS * SATURATION_BINS + gb])
    out = np.bincount(codes, minlength=COLOUR_BINS).astype(np.float64) / len(px)
    return (np.rint(out * COLOUR_SCALE) / COLOUR_SCALE).astype(np.float32)


def bhattacharyya(query: np.ndarray, histograms: np.ndarray) -> np.ndarray:
    """The Bhattacharyya coefficient of ``query`` (``(B,)``) with each row of
    ``histograms`` (``(V, B)``): ``(V,)`` float64 in [0, 1] for normalised histograms."""
    q = np.sqrt(np.asarray(query, np.float64))
    return np.sqrt(np.asarray(histograms, np.float64)) @ q
