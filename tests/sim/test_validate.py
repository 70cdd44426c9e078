"""Scene validation at its boundaries: an object on the table top to within ``TOUCH_M``
(exactly at the limit, just inside and just beyond, on each edge, for boxes and round
objects), and overlapping objects found wherever the sweep along x meets them (issue 15:
the mutation run found these limits untested)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import ObjectSpec, SceneError, SceneSpec, Shape, TableSpec
from sim.world import TOUCH_M, footprints_overlap

# x 0.75..1.25, y -0.5..0.5: edges, and half-sizes below, that are exact binary fractions
TABLE = TableSpec(center=(1.0, 0.0), size=(0.5, 1.0))
(X0, X1), (Y0, Y1) = TABLE.x_range, TABLE.y_range


def _box(oid: int, position: tuple[float, float]) -> ObjectSpec:
    return ObjectSpec(oid, f"box{oid}", ("box",), Shape.BOX, (0.125, 0.25, 0.1), position)


def _can(oid: int, position: tuple[float, float]) -> ObjectSpec:
    # the two diameters may differ by ObjectSpec's tolerance (1e-9 m); the first is the one
    # every footprint uses (ObjectSpec.radius, footprints_overlap, point_in_footprint)
    return ObjectSpec(oid, f"can{oid}", ("can",), Shape.CAN, (0.125, 0.125 + 5e-10, 0.1),
                      position)


def _half(o: ObjectSpec, axis: int) -> float:
    return o.size[axis] / 2 if o.shape is Shape.BOX else o.radius


def _scene(*objects: ObjectSpec) -> SceneSpec:
    return SceneSpec("boundary", objects, table=TABLE)


def _centre(extreme: float, half: float, high: bool) -> float:
    """The centre whose footprint reaches exactly ``extreme`` in floating point (the sum
    the validation computes, ``centre + half`` or ``centre - half``)."""
    c = extreme - half if high else extreme + half
    for _ in range(64):
        got = c + half if high else c - half
        if got == extreme:
            return c
        c = math.nextafter(c, -math.inf if got > extreme else math.inf)
    raise AssertionError(f"no centre reaches {extreme!r} with half-size {half!r}")


def _beyond(c: float, half: float, high: bool) -> float:
    """The nearest centre after ``c`` whose footprint reaches further out."""
    reach = c + half if high else c - half
    while (c + half if high else c - half) == reach:
        c = math.nextafter(c, math.inf if high else -math.inf)
    return c


_EDGES = {"x0": (0, X0, False), "x1": (0, X1, True), "y0": (1, Y0, False),
          "y1": (1, Y1, True)}


def _place(make: object, edge: str, over: float | str) -> ObjectSpec:
    """An object touching ``edge`` of the table top, its footprint ``over`` metres beyond
    it (negative: inside), "limit" for exactly ``TOUCH_M`` beyond (as the validation
    computes it) or "past" for the nearest position further out."""
    axis, line, high = _EDGES[edge]
    probe = make(1, (1.0, 0.0))  # type: ignore[operator]
    half = _half(probe, axis)
    out = 1.0 if high else -1.0
    limit = line + TOUCH_M if high else line - TOUCH_M
    if over in ("limit", "past"):
        c = _centre(limit, half, high)
        if over == "past":
            c = _beyond(c, half, high)
    else:
        assert isinstance(over, float)
        c = line + out * over - out * half
    centre = [TABLE.center[0], TABLE.center[1]]
    centre[axis] = c
    return make(1, (centre[0], centre[1]))  # type: ignore[no-any-return,operator]


@pytest.mark.parametrize("make", [_box, _can], ids=["box", "can"])
@pytest.mark.parametrize("edge", list(_EDGES))
@pytest.mark.parametrize("over, valid", [
    (-0.001, True), (0.0, True), (TOUCH_M / 2, True), ("limit", True),
    ("past", False), (2 * TOUCH_M, False), (0.001, False)],
    ids=["inside", "flush", "half", "limit", "past", "twice", "1mm"])
def test_an_object_may_reach_touch_m_beyond_each_edge_of_the_table(
        make: object, edge: str, over: float | str, valid: bool) -> None:
    o = _place(make, edge, over)
    axis, line, high = _EDGES[edge]
    reach = o.position[axis] + (_half(o, axis) if high else -_half(o, axis))
    if over == "limit":  # the construction is exact: the footprint ends at the limit
        assert reach == (line + TOUCH_M if high else line - TOUCH_M)
    if valid:
        _scene(o)
    else:
        with pytest.raises(SceneError, match=r"objects\[0\] \(id 1, '\w+'\)\.position: .* "
                                             r"puts the object \(partly\) off the table top"):
            _scene(o)


def test_a_long_box_is_held_to_its_own_extent_on_each_axis() -> None:
    # 0.125 m along x, 0.25 m along y: inside along y by its short half is not enough
    _scene(_box(1, (1.0, Y1 - 0.125)))
    with pytest.raises(SceneError, match="off the table top"):
        _scene(_box(1, (1.0, Y1 - 0.0625)))
    with pytest.raises(SceneError, match="off the table top"):
        _scene(_box(1, (X1 - 0.0625 + 0.01, 0.0)))


# Cans of radius 0.0625 m: the sweep along x must meet every overlapping pair
@pytest.mark.parametrize("positions, pair", [
    # an isolated object first along x (nothing within its window), then a pair offset
    # along x (not only along y) away from y = 0
    ([(0.82, -0.4), (1.0, 0.1), (1.1, 0.1)], (1, 2)),
    ([(0.82, -0.4), (1.0, -0.3), (1.1, -0.3)], (1, 2)),
    # a third object between the pair along y, far along x
    ([(0.85, -0.02), (1.15, 0.0), (0.85, 0.02)], (0, 2)),
    # a third object between the pair along x, far along y
    ([(0.85, 0.0), (0.9, 0.4), (0.95, 0.0)], (0, 2)),
    # the pair given in the other order, and two separate pairs (the first is named)
    ([(1.1, 0.1), (1.0, 0.1)], (0, 1)),
    ([(0.85, 0.3), (0.95, 0.3), (1.05, -0.3), (1.15, -0.3)], (0, 1)),
])
def test_overlapping_objects_are_found_wherever_they_stand(
        positions: list[tuple[float, float]], pair: tuple[int, int]) -> None:
    cans = [_can(i + 1, p) for i, p in enumerate(positions)]
    i, j = pair
    with pytest.raises(SceneError, match=rf"objects\[{i}\] \(id {i + 1}, 'can{i + 1}'\) and "
                                         rf"objects\[{j}\] \(id {j + 1}, 'can{j + 1}'\) "
                                         "overlap"):
        _scene(*cans)


def test_objects_side_by_side_along_either_axis_do_not_overlap() -> None:
    _scene(_can(1, (0.82, -0.4)), _can(2, (1.0, 0.1)), _can(3, (1.125, 0.1)),
           _can(4, (1.0, 0.225)), _box(5, (1.0 + 0.0625 + 0.0625, 0.1 + 0.0625 + 0.125)))


def _at_the_limit(theta: float) -> tuple[float, float] | None:
    """A centre for a second can at angle ``theta`` from a can at (1.0, 0.0) whose centre
    distance, as numpy's ``hypot`` computes it, is exactly the overlap limit
    (two radii less ``TOUCH_M``), or ``None`` if rounding skips it."""
    limit = 0.0625 + 0.0625 - TOUCH_M
    x = 1.0 + limit * math.cos(theta)
    y = limit * math.sin(theta)
    for _ in range(8):
        d = float(np.hypot(x - 1.0, y))
        if d == limit:
            return (x, y)
        y = math.nextafter(y, -math.inf if d > limit else math.inf)
    return None


def test_two_cans_at_the_limit_are_refused_exactly_when_their_footprints_overlap() -> None:
    # at exactly the limit the last bit decides, and numpy's and Python's hypot (the sweep's
    # prefilter and footprints_overlap) differ in it for some angles: the prefilter must
    # never refuse a pair that footprints_overlap would call overlapping
    first = _can(1, (1.0, 0.0))
    cases: dict[bool, list[ObjectSpec]] = {True: [], False: []}
    for k in range(3000):
        at = _at_the_limit(0.1 + k * 1e-4)
        if at is None:
            continue
        second = _can(2, at)
        bucket = cases[footprints_overlap(first, second)]
        if len(bucket) < 4:
            bucket.append(second)
    assert cases[False]  # the usual outcome at the limit: touching, not overlapping
    for overlapping, seconds in cases.items():
        for second in seconds:
            if overlapping:
                with pytest.raises(SceneError, match="overlap"):
                    _scene(first, second)
            else:
                _scene(first, second)
