"""The checks every scene input goes through: finite numbers, positive extents, colours.

Scene records (:mod:`sim.poses`, :mod:`sim.world`, :mod:`sim.rig`, :mod:`sim.scene`)
validate their fields on construction with these helpers, so that a bad value raises a
one-line :class:`~sim.errors.SceneError` naming the field and the value.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from sim.errors import SceneError
from sim.objects import RGB

__all__ = ["check_color", "check_finite", "check_positive"]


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


def check_color(v: Any, where: str) -> RGB:
    """``v`` as an ``(r, g, b)`` of integers 0-255, or :class:`SceneError`."""
    if not isinstance(v, list | tuple) or len(v) != 3 or any(
            isinstance(e, bool) or not isinstance(e, int) or not 0 <= e <= 255 for e in v):
        raise SceneError(f"{where} must be [r, g, b] with integers 0-255, got {v!r}")
    return (int(v[0]), int(v[1]), int(v[2]))
