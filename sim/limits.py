"""The documented limits of every scene input, and the checks that enforce them.

A scene file is data from anywhere: before anything is rendered or allocated, every value
is checked against an explicit bound (the table in ``docs/scene-spec.md``, "Limits",
lists them with their reasons), and the memory a session's renders will take is
estimated from the image and texture sizes (:func:`sim.validate.render_memory_bytes`) and
checked against :data:`MAX_RENDER_BYTES`. An exceeding value raises a one-line
:class:`~sim.errors.SceneError` that names the field, the value and the limit.

Scene records (:mod:`sim.poses`, :mod:`sim.world`, :mod:`sim.rig`, :mod:`sim.scene`)
validate their fields on construction with the helpers here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from sim.errors import SceneError
from sim.objects import RGB

__all__ = [
    "MAX_CAMERA_RATE_HZ",
    "MAX_CATEGORIES",
    "MAX_COLORS",
    "MAX_DEPTH_M",
    "MAX_DIALOGUE_LINES",
    "MAX_DIALOGUE_TIME_S",
    "MAX_EDGE_WIDTH_PX",
    "MAX_IMAGE_PIXELS",
    "MAX_IMAGE_SIDE_PX",
    "MAX_LASER_BEAMS",
    "MAX_LASER_RATE_HZ",
    "MAX_NAME_CHARS",
    "MAX_OBJECTS",
    "MAX_OBJECT_ID",
    "MAX_RENDER_BYTES",
    "MAX_ROOM_HEIGHT_M",
    "MAX_ROOM_SIZE_M",
    "MAX_SCENE_FILE_BYTES",
    "MAX_SEED",
    "MAX_START_NS",
    "MAX_TEXTURE_SEED",
    "MAX_TEXT_CHARS",
    "MAX_TF_RATE_HZ",
    "MAX_WALL_THICKNESS_M",
    "MIN_OBJECT_SIZE_M",
    "MIN_RATE_HZ",
    "check_color",
    "check_count",
    "check_finite",
    "check_int",
    "check_number",
    "check_positive",
    "check_text",
]

# ----------------------------------------------------------------------------- the world
MAX_ROOM_SIZE_M = 50.0
"""Largest extent of the room along x or y (m); the table, and every object, is inside."""
MAX_ROOM_HEIGHT_M = 10.0
"""Highest ceiling (m); every object's top is below the room's ceiling."""
MAX_WALL_THICKNESS_M = 1.0
"""Thickest wall (m)."""
MIN_OBJECT_SIZE_M = 0.005
"""Smallest extent of an object (m): thinner than 5 mm is below what the sensors resolve."""
MAX_OBJECTS = 1000
"""Most objects in a scene (each has its own label texture)."""
MAX_OBJECT_ID = 65535
"""Object ids are 1..65535: the instance mask is uint16 and 0 is "no object"."""
MAX_COLORS = 16
"""Most base colours of one object's label."""
MAX_CATEGORIES = 32
"""Most categories of one object."""
MAX_TEXTURE_SEED = 2**32 - 1
"""``texture_seed`` is 0..2**32-1 (the texture generator's seed word)."""

# ---------------------------------------------------------------------------- the sensors
MAX_IMAGE_SIDE_PX = 8192
"""Widest and tallest camera image (px)."""
MAX_IMAGE_PIXELS = 4096 * 4096
"""Most pixels of one camera image (16.8 megapixels)."""
MIN_RATE_HZ = 0.01
"""Slowest sensor rate (Hz): a frame every 100 s."""
MAX_CAMERA_RATE_HZ = 120.0
"""Fastest camera (the Kinect v1 runs at 30 Hz, fast machine-vision cameras at 120)."""
MAX_LASER_RATE_HZ = 100.0
"""Fastest laser scanner (the UTM-30LX scans at 40 Hz)."""
MAX_TF_RATE_HZ = 1000.0
"""Fastest ``/tf`` publication."""
MAX_LASER_BEAMS = 16384
"""Most beams of one laser scan (the UTM-30LX has 1081)."""
MAX_EDGE_WIDTH_PX = 32
"""Widest depth-edge band of the Kinect noise model (px)."""
MAX_DEPTH_M = 65.535
"""Farthest end of a depth camera's range (m): the depth image holds uint16 millimetres."""

# ---------------------------------------------------------------------- time, text, files
MAX_SEED = 2**63 - 1
"""``seed`` is 0..2**63-1."""
MAX_START_NS = 4_102_444_800_000_000_000
"""Latest ``start_ns``: 2100-01-01T00:00:00Z (every capture time fits an int64)."""
MAX_DIALOGUE_TIME_S = 86_400.0
"""Latest dialogue line, seconds after ``start_ns`` (a day)."""
MAX_DIALOGUE_LINES = 10_000
"""Most lines of a dialogue script."""
MAX_NAME_CHARS = 200
"""Longest scene, object or category name and frame id (characters)."""
MAX_TEXT_CHARS = 10_000
"""Longest dialogue line or scene description (characters)."""
MAX_SCENE_FILE_BYTES = 16 * 2**20
"""Largest scene file or text (16 MiB)."""

# ----------------------------------------------------------------------------- rendering
MAX_RENDER_BYTES = 3 * 2**30
"""Most memory a simulated session's renders may take (3 GiB), as estimated by
:func:`sim.validate.render_memory_bytes` from the image sizes, the supersampling and the
objects' label textures."""


# ------------------------------------------------------------------------------ checks
def check_finite(values: Iterable[Any], n: int, what: str) -> None:
    """``values`` are ``n`` finite numbers (not booleans), or :class:`SceneError`."""
    vals = tuple(values)
    if len(vals) != n or any(isinstance(v, bool) or not isinstance(v, int | float)
                             or not math.isfinite(v) for v in vals):
        shown = vals[0] if n == 1 and len(vals) == 1 else vals
        raise SceneError(f"{what} must be {n} finite number(s), got {shown!r}")


def check_positive(values: Iterable[Any], n: int, what: str) -> None:
    """``values`` are ``n`` finite numbers > 0, or :class:`SceneError`."""
    vals = tuple(values)
    check_finite(vals, n, what)
    if any(v <= 0 for v in vals):
        raise SceneError(f"{what} must be > 0, got {vals[0] if n == 1 else vals!r}")


def check_number(v: Any, what: str, lo: float, hi: float, unit: str = "") -> float:
    """``v`` as a float in ``[lo, hi]``, or :class:`SceneError` naming the limit."""
    check_finite((v,), 1, what)
    if not lo <= v <= hi:
        u = f" {unit}" if unit else ""
        raise SceneError(f"{what} must be from {lo:g} to {hi:g}{u}, got {v!r}")
    return float(v)


def check_int(v: Any, what: str, lo: int, hi: int) -> int:
    """``v`` as an int in ``[lo, hi]`` (not a boolean), or :class:`SceneError`."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise SceneError(f"{what} must be an integer from {lo} to {hi}, got {v!r}")
    if not lo <= v <= hi:
        raise SceneError(f"{what} must be an integer from {lo} to {hi}, got {v}")
    return v


def check_count(n: int, what: str, limit: int) -> None:
    """At most ``limit`` entries of ``what``, or :class:`SceneError`."""
    if n > limit:
        raise SceneError(f"{what}: {n} entries, above the limit of {limit}")


def check_text(v: Any, what: str, limit: int, *, empty: bool = False) -> str:
    """``v`` as a string of at most ``limit`` characters (non-blank unless ``empty``)."""
    if not isinstance(v, str) or (not empty and not v.strip()):
        raise SceneError(f"{what} must be a non-empty string, got {v!r}" if not empty
                         else f"{what} must be a string, got {v!r}")
    if len(v) > limit:
        raise SceneError(f"{what}: {len(v)} characters, above the limit of {limit}")
    return v


def check_color(v: Any, where: str) -> RGB:
    """``v`` as an ``(r, g, b)`` of integers 0-255, or :class:`SceneError`."""
    if not isinstance(v, list | tuple) or len(v) != 3 or any(
            isinstance(e, bool) or not isinstance(e, int) or not 0 <= e <= 255 for e in v):
        raise SceneError(f"{where} must be [r, g, b] with integers 0-255, got {v!r}")
    return (int(v[0]), int(v[1]), int(v[2]))
