"""A cluster's height profile: where its footprint changes from one horizontal slice to
the next (the geometric cue of :mod:`pipeline.perception.split` for stacks).

:func:`layer_heights` slices a cluster's points by ``layer_bin_m`` and finds the heights
where the footprint grows abruptly going down: by its larger extent in x and y, or (the
caller's second reading, ``area=True``) by the area of each slice's least rectangle seen
from above, and where a lone face turns (a box turned on another).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from pipeline.perception.frame import PerceptionConfig

__all__ = ["FACE_AGREE_DEG", "FACE_GAP", "FACE_RUN", "FACE_TURN_DEG", "LINE_ASPECT",
           "PROFILE_POINTS", "layer_heights", "stack_heights"]


def layer_heights(points: np.ndarray, config: PerceptionConfig, floor_z: float,
                  min_part_height_m: float, sorted_z: np.ndarray | None = None,
                  area: bool = False) -> list[float]:
    """Heights where the cluster's footprint grows abruptly going down (candidate stack
    boundaries), most pronounced first (a lone face's turns: lowest first). ``floor_z``
    is the height the cluster stands on (the table); ``sorted_z`` the points' heights
    sorted (float64), when at hand (at most :data:`PROFILE_POINTS` points: no
    subsample). The footprint's width is the larger of its extents in x and y; with
    ``area``, the square root of the area of its least rectangle seen from above
    (:func:`_rect_widths`), where a slice is a surface (both sides at least
    ``min_object_size_m``): it shrinks with every side of the footprint, where the
    larger extent follows one side only; and where that finds none, the turns of a lone
    face (:func:`_face_turns`)."""
    sl = _slices(points, config, floor_z, sorted_z)
    if sl is None:
        return []
    return (_by_area(sl, config, floor_z, min_part_height_m) if area
            else _by_extent(sl, config, floor_z, min_part_height_m))


def stack_heights(points: np.ndarray, config: PerceptionConfig, floor_z: float,
                  min_part_height_m: float, sorted_z: np.ndarray | None = None,
                  ) -> tuple[list[float], bool]:
    """:func:`layer_heights` by the larger extent, or where it finds none, with
    ``area``: the heights, and whether they are the second reading's (from one slicing
    of the points)."""
    sl = _slices(points, config, floor_z, sorted_z)
    if sl is None:
        return [], False
    cuts = _by_extent(sl, config, floor_z, min_part_height_m)
    if cuts:
        return cuts, False
    return _by_area(sl, config, floor_z, min_part_height_m), True


_MIN_BIN_POINTS = 8
"""A slice of the profile with fewer points has no width."""


@dataclass(frozen=True, slots=True)
class _Slices:
    """A cluster's points sliced by height: ``xy`` ``(2, N)`` float64, ``which`` each
    point's slice, ``count`` per slice, the slices' lower ``bins`` and the ``top``."""

    xy: np.ndarray
    which: np.ndarray
    count: np.ndarray
    bins: np.ndarray
    top: float


def _slices(points: np.ndarray, config: PerceptionConfig, floor_z: float,
            sorted_z: np.ndarray | None) -> _Slices | None:
    pts = np.asarray(points).reshape(-1, 3)
    if len(pts) < 2 * config.min_part_points:
        return None
    if len(pts) > PROFILE_POINTS:  # a regular subsample: the profile's shape is the same
        pts = pts[::len(pts) // PROFILE_POINTS + 1]
        sorted_z = None
    cols = np.array(pts.T, dtype=np.float64)  # x, y, z as contiguous rows
    z = cols[2]
    top = _sorted_percentile(np.sort(z) if sorted_z is None else sorted_z, 99.5)
    bins = np.arange(floor_z, top + config.layer_bin_m, config.layer_bin_m)
    if len(bins) < 4:
        return None
    # np.digitize of increasing bins is this search; the clip keeps the top slice's
    # points (and any below the floor) in the end slices
    which = np.searchsorted(bins, z, side="right")
    which -= 1
    np.clip(which, 0, len(bins) - 2, out=which)
    count = np.bincount(which, minlength=len(bins) - 1)
    return _Slices(cols[:2], which, count, bins, top)


def _by_extent(sl: _Slices, config: PerceptionConfig, floor_z: float,
               min_part_height_m: float) -> list[float]:
    width = np.max(_grouped_range(sl.which, sl.xy, sl.count), axis=0)
    width[sl.count < _MIN_BIN_POINTS] = np.nan
    return _steps(width, sl, config, floor_z, min_part_height_m)


def _by_area(sl: _Slices, config: PerceptionConfig, floor_z: float,
             min_part_height_m: float) -> list[float]:
    width, facing = _rect_widths(sl.which, sl.xy, sl.count, _MIN_BIN_POINTS,
                                 config.min_object_size_m)
    return (_steps(width, sl, config, floor_z, min_part_height_m)
            or _face_turns(facing, sl.bins, floor_z, sl.top, min_part_height_m))


def _steps(width: np.ndarray, sl: _Slices, config: PerceptionConfig, floor_z: float,
           min_part_height_m: float) -> list[float]:
    """The heights where ``width`` (per slice) shrinks abruptly going up, most
    pronounced first."""
    nb, top = len(sl.bins) - 1, sl.top
    # every boundary b (2 <= b < nb - 2) at once: the two slices below it, [b-2, b),
    # against the two above it, [b, b+2); a NaN slice (too few points) rules it out
    b = np.arange(2, nb - 2)
    w_lo = np.minimum(width[b - 2], width[b - 1])
    w_hi = np.maximum(width[b], width[b + 1])
    step = w_lo - w_hi
    hb = sl.bins[b]
    with np.errstate(invalid="ignore"):
        ok = (~np.isnan(step) & (step >= config.layer_min_step_m)
              & (step >= config.layer_min_shrink * w_lo)
              & (hb - floor_z >= min_part_height_m) & (top - hb >= min_part_height_m))
    out = [(float(st), float(hh)) for st, hh in zip(step[ok], hb[ok], strict=True)]
    out.sort(key=lambda s: -s[0])
    chosen: list[float] = []
    for _, h in out:
        if all(abs(h - c) > 2 * config.layer_bin_m for c in chosen):
            chosen.append(h)
    return chosen


PROFILE_POINTS = 4000
"""At most this many of a cluster's points (a regular subsample) make its height profile."""

FACE_TURN_DEG = 20.0
"""A cluster's lone face turns by at least this (degrees, seen from above) from one
height to the next: two objects, one turned on the other (mOSD's learn23)."""

FACE_AGREE_DEG = 10.0
"""Neighbouring slices of one face agree in direction within this (degrees)."""

FACE_RUN = 3
"""A face is a run of at least this many neighbouring line slices that agree."""

FACE_GAP = 5
"""At most this many slices (of ``layer_bin_m``) between two faces (the top of the
lower object) for their turn to be a boundary."""

LINE_ASPECT = 0.15
"""A slice is one face seen from above (a line, with a direction) when its least
rectangle is at most this many times as wide as long."""


def _turn(a: float, b: float) -> float:
    """The angle between two directions of lines (degrees, 0-90)."""
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


def _face_turns(facing: np.ndarray, bins: np.ndarray, floor_z: float, top: float,
                min_part_height_m: float) -> list[float]:
    """Heights where a cluster's lone face turns, lowest first: runs of at least
    :data:`FACE_RUN` neighbouring line slices, each agreeing with the next within
    :data:`FACE_AGREE_DEG`, one above the other at most :data:`FACE_GAP` slices apart,
    whose directions differ by :data:`FACE_TURN_DEG` or more; the height is the bottom
    of the upper run. One object's faces keep their direction at every height (a box's;
    the chord of a cylinder's visible side is no line); a box turned on another does
    not."""
    runs: list[list[int]] = []
    for k in range(len(facing)):
        if np.isnan(facing[k]):
            continue
        if runs and runs[-1][-1] == k - 1 and _turn(facing[k - 1], facing[k]) <= FACE_AGREE_DEG:
            runs[-1].append(k)
        else:
            runs.append([k])
    faces = [r for r in runs if len(r) >= FACE_RUN]
    out: list[float] = []
    for low, up in itertools.pairwise(faces):
        if up[0] - low[-1] - 1 > FACE_GAP or _turn(facing[low[-1]], facing[up[0]]) \
                < FACE_TURN_DEG:
            continue
        h = float(bins[up[0]])
        if h - floor_z >= min_part_height_m and top - h >= min_part_height_m:
            out.append(h)
    return out


def _rect_widths(which: np.ndarray, xy: np.ndarray, count: np.ndarray, min_points: int,
                 min_side_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Per slice (``which``: each point's slice, ``xy``: ``(2, N)``) of at least
    ``min_points`` points, from the least rectangle around its points seen from above
    (OpenCV's ``minAreaRect``): the square root of its area, NaN where it is narrower
    than ``min_side_m`` (one face seen edge-on: a line, whose area says nothing); and
    the direction of its long side (degrees, 0-180) where the slice is a line
    (:data:`LINE_ASPECT`) at least ``min_side_m`` long, NaN elsewhere."""
    out = np.full(len(count), np.nan)
    facing = np.full(len(count), np.nan)
    order = np.argsort(which, kind="stable")
    pts = np.ascontiguousarray(xy.T[order], dtype=np.float32)
    starts = np.concatenate([[0], np.cumsum(count)])
    for k in np.flatnonzero(count >= min_points):
        _, (w, h), angle = cv2.minAreaRect(pts[starts[k]:starts[k + 1]])
        if min(w, h) >= min_side_m:
            out[k] = math.sqrt(w * h)
        if min(w, h) <= LINE_ASPECT * max(w, h) and max(w, h) >= min_side_m:
            facing[k] = (angle if w >= h else angle + 90.0) % 180.0
    return out, facing


def _sorted_percentile(sorted_values: np.ndarray, q: float) -> float:
    """The ``q`` percentile (0-100) of sorted float64 values, as :func:`numpy.percentile`
    (and :func:`~pipeline.perception.geometry.column_percentiles`) computes it."""
    n = len(sorted_values)
    pos = q / 100.0 * (n - 1)
    lo = int(np.floor(pos))
    a, b = float(sorted_values[lo]), float(sorted_values[min(lo + 1, n - 1)])
    return a + (b - a) * (pos - lo)


def _grouped_range(group: np.ndarray, values: np.ndarray, count: np.ndarray,
                   q: float = 0.03) -> np.ndarray:
    """Per row of ``values`` (``(K, N)`` float64) and per group, the spread between the
    ``q`` and ``1 - q`` quantiles of the row's values in that group (nearest rank; NaN for
    an empty group): ``(K, len(count))``. Vectorised by one sort per row of the key
    ``group * span + value``, which orders by group, then by value."""
    if values.shape[1] == 0:
        return np.full((values.shape[0], len(count)), np.nan)
    starts = np.concatenate([[0], np.cumsum(count)[:-1]])
    last = np.maximum(count - 1, 0)
    n = values.shape[1] - 1
    at_lo = np.minimum(starts + np.floor(q * last).astype(np.int64), n)
    at_hi = np.minimum(starts + np.ceil((1 - q) * last).astype(np.int64), n)
    groups = np.arange(len(count), dtype=np.float64)
    out = np.full((values.shape[0], len(count)), np.nan)
    for k, row in enumerate(values):  # row by row: numpy's 2-D sorts and reductions
        vmin = float(row.min())       # along rows are several times slower
        span = float(row.max()) - vmin + 1.0
        key = group * span
        key += row - vmin
        key.sort()
        offset = groups * span
        np.subtract(key[at_hi] - offset, key[at_lo] - offset, out=out[k], where=count > 0)
    return out
