from __future__ import annotations

import numpy as np

from pipeline.perception.frame import PerceptionConfig
from pipeline.perception.geometry import sample_points
from pipeline.perception.split import (
    PartGuess,
    join_top_faces,
    layer_heights,
    merge_nested,
    overlapping_footprints,
    recognition_split,
    resting_heights,
    side_by_side,
    size_consistent,
)


def _box_surface(c, s, n, rng):
    return rng.uniform(np.asarray(c) - np.asarray(s) / 2, np.asarray(c) + np.asarray(s) / 2,
                       (n, 3))


def test_layers_of_a_narrow_box_on_a_wide_one() -> None:
    rng = np.random.default_rng(0)
    low = _box_surface((0, 0, 0.05), (0.2, 0.2, 0.1), 6000, rng)
    up = _box_surface((0, 0, 0.15), (0.08, 0.08, 0.1), 3000, rng)
    cuts = layer_heights(np.vstack([low, up]), PerceptionConfig(), 0.0, 0.03)
    assert cuts and abs(cuts[0] - 0.10) <= 0.011


def _seen_box(c, s, turn_deg, n, rng, hole=None):
    """Points on what a sensor at -x sees of a box turned about z: its faces toward -x and
    -y and its top, less the footprint ``hole`` (half sizes) of a box standing on it."""
    c, s = np.asarray(c, float), np.asarray(s, float)
    u = rng.uniform(-0.5, 0.5, (3 * n, 3)) * s
    u[:n, 0] = -s[0] / 2
    u[n:2 * n, 1] = -s[1] / 2
    u[2 * n:, 2] = s[2] / 2
    if hole is not None:
        top = u[2 * n:]
        u = np.vstack([u[:2 * n], top[(np.abs(top[:, 0]) >= hole[0])
                                      | (np.abs(top[:, 1]) >= hole[1])]])
    t = np.radians(turn_deg)
    rot = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    return u @ rot.T + c


def test_layers_by_area_where_the_larger_extent_barely_shrinks() -> None:
    """A flat box on a larger one, both seen on two faces (mOSD's learn17): every side of
    the footprint shrinks by about a third at the step, but the larger extent in x or y,
    measured just below it on the lower box's half-covered top, by less than a quarter.
    The area of the least rectangle finds the step at any turn; one box has none."""
    rng = np.random.default_rng(0)
    cfg = PerceptionConfig()
    for turn in (0, 30, 60):
        low = _seen_box((0, 0, 0.025), (0.14, 0.31, 0.05), turn, 800, rng,
                        hole=(0.0475, 0.11))
        up = _seen_box((0, 0, 0.075), (0.095, 0.22, 0.05), turn, 600, rng)
        pts = np.vstack([low, up])
        cuts = layer_heights(pts, cfg, 0.0, 0.02, area=True)
        assert cuts and abs(cuts[0] - 0.05) <= 0.011, (turn, cuts)
        one = _seen_box((0, 0, 0.05), (0.14, 0.31, 0.1), turn, 1200, rng)
        assert layer_heights(one, cfg, 0.0, 0.02, area=True) == []
    # the larger extent misses the step of such a stack square to the axes
    rng = np.random.default_rng(0)
    low = _seen_box((0, 0, 0.025), (0.14, 0.31, 0.05), 0, 800, rng, hole=(0.0475, 0.11))
    up = _seen_box((0, 0, 0.075), (0.095, 0.22, 0.05), 0, 600, rng)
    assert layer_heights(np.vstack([low, up]), cfg, 0.0, 0.02) == []


def test_no_layers_by_area_of_faces_seen_edge_on() -> None:
    """One face seen straight on is a line from above at every height: its area says
    nothing, so no step is read from it."""
    rng = np.random.default_rng(1)
    face = rng.uniform((-0.001, -0.15, 0.0), (0.001, 0.15, 0.05), (1500, 3))
    narrow = rng.uniform((-0.001, -0.05, 0.05), (0.001, 0.05, 0.10), (1000, 3))
    assert layer_heights(np.vstack([face, narrow]), PerceptionConfig(), 0.0, 0.02,
                         area=True) == []


def _face_seen(rng, centre, length, turn_deg, z0, z1, n):
    """Points on one vertical face seen edge-on from above (a line ``length`` long in the
    direction ``turn_deg``), from height ``z0`` to ``z1``, with 2 mm of noise across."""
    t = np.radians(turn_deg)
    along = rng.uniform(-length / 2, length / 2, n)
    across = rng.normal(0.0, 0.002, n)
    x = centre[0] + along * np.cos(t) - across * np.sin(t)
    y = centre[1] + along * np.sin(t) + across * np.cos(t)
    return np.column_stack([x, y, rng.uniform(z0, z1, n)])


def test_layers_where_a_lone_face_turns() -> None:
    """A box turned on another, each seen on one face only (mOSD's learn23): the
    footprint neither grows nor shrinks, but the face's direction seen from above turns
    by 40 degrees at the lower box's top; one face keeps its direction."""
    rng = np.random.default_rng(2)
    cfg = PerceptionConfig()
    low = _face_seen(rng, (0.0, 0.0), 0.19, 66.0, 0.0, 0.05, 800)
    top = rng.uniform((-0.06, -0.08, 0.05), (0.06, 0.08, 0.056), (300, 3))
    up = _face_seen(rng, (0.0, 0.0), 0.22, 106.0, 0.056, 0.15, 1500)
    cuts = layer_heights(np.vstack([low, top, up]), cfg, 0.0, 0.02, area=True)
    assert cuts and abs(cuts[0] - 0.055) <= 0.011, cuts
    assert layer_heights(np.vstack([low, top, up]), cfg, 0.0, 0.02) == []
    # the same face all the way up (a top face half-way is no turn), or one turned
    # by less than 20 degrees: no cut
    for turn in (66.0, 78.0):
        same = _face_seen(rng, (0.0, 0.0), 0.22, turn, 0.056, 0.15, 1500)
        assert layer_heights(np.vstack([low, top, same]), cfg, 0.0, 0.02, area=True) == []


def test_no_layers_in_one_box() -> None:
    rng = np.random.default_rng(0)
    pts = _box_surface((0, 0, 0.1), (0.1, 0.1, 0.2), 6000, rng)
    assert layer_heights(pts, PerceptionConfig(), 0.0, 0.03) == []


def test_size_filter() -> None:
    assert size_consistent((0.07, 0.08, 0.12), (0.075, 0.08, 0.12), 0.5)
    assert not size_consistent((0.08, 0.08, 0.23), (0.075, 0.08, 0.12), 0.5)
    assert not size_consistent((0.40, 0.08, 0.12), (0.075, 0.08, 0.12), 0.5)
    # its top cut off by the image's border: any shorter, never much taller
    assert not size_consistent((0.05, 0.14, 0.07), (0.05, 0.14, 0.20), 0.5)
    assert size_consistent((0.05, 0.14, 0.07), (0.05, 0.14, 0.20), 0.5, top_seen=False)
    assert not size_consistent((0.05, 0.14, 0.31), (0.05, 0.14, 0.20), 0.5, top_seen=False)
    assert not size_consistent((0.40, 0.14, 0.07), (0.05, 0.14, 0.20), 0.5, top_seen=False)


def _samples(pts, parts):
    return [sample_points(pts, p) for p in parts]


def test_a_depth_part_rests_on_a_nearer_part_below_it() -> None:
    """A box set back on another (its front face behind the lower one's) is a part of
    its own by depth; it rests on the lower one when its lowest points are not below the
    lower one's top. One standing on the table behind the lower one is seen down to
    below that top (the sensor looks down over it) and keeps the table; so does one
    beside it (no common sides)."""
    rng = np.random.default_rng(4)
    # a box 10 cm deep seen from the front and above: its front face and its top
    front = np.vstack([_box_surface((0.60, 0.0, 0.05), (0.01, 0.20, 0.10), 1500, rng),
                       _box_surface((0.65, 0.0, 0.10), (0.10, 0.20, 0.002), 800, rng)])
    on = _box_surface((0.66, 0.0, 0.15), (0.01, 0.14, 0.10), 1500, rng)       # bottom 0.10
    behind = _box_surface((0.72, 0.0, 0.11), (0.01, 0.14, 0.06), 1500, rng)   # seen from 0.08
    beside = _box_surface((0.66, 0.30, 0.15), (0.01, 0.14, 0.10), 1500, rng)
    behind_high = _box_surface((0.72, 0.0, 0.15), (0.01, 0.14, 0.10), 1500, rng)
    pts = np.vstack([front, on, behind, beside, behind_high]).astype(np.float32)
    ids = np.split(np.arange(len(pts)),
                   np.cumsum([len(front), len(on), len(behind), len(beside)]))

    def rest(a: int, b: int) -> tuple[list[float], list[tuple[np.ndarray, float]]]:
        parts = [ids[a], ids[b]]
        return resting_heights(pts, np.concatenate(parts), parts, _samples(pts, parts),
                               [0.0, 0.0], 0.02, 60)

    heights, mid = rest(0, 1)
    assert heights[0] == 0.0 and abs(heights[1] - 0.10) < 0.005 and mid == []
    assert rest(0, 2) == ([0.0, 0.0], [])
    assert rest(0, 3) == ([0.0, 0.0], [])
    # beyond the lower box's back: standing behind it, whatever its visible bottom
    assert rest(0, 4) == ([0.0, 0.0], [])
    assert rest(1, 0)[0][1] == 0.0   # nor does the nearer part rest on the farther one
    # the same scene seen along y (a camera turned 90 degrees): the same answers
    t = pts[:, [1, 0, 2]].copy()
    t[:, 0] *= -1
    parts = [ids[0], ids[1]]
    turned = resting_heights(t, np.concatenate(parts), parts, _samples(t, parts),
                             [0.0, 0.0], 0.02, 60,
                             view=np.pi / 2)
    assert abs(turned[0][1] - 0.10) < 0.005


def test_the_scattered_points_between_a_resting_part_and_its_support_are_an_object() -> None:
    """A dark box lying flat between two (seed 0's scene 0: a chocolate box between
    crackers and cereal) returns a few scattered readings, in no depth part: the cluster's
    points in no part within the gap (3 cm) and the parts' sides are an object
    standing on the lower part's top; too few of them (or no gap) are none."""
    rng = np.random.default_rng(6)
    low = np.vstack([_box_surface((0.60, 0.0, 0.05), (0.01, 0.20, 0.10), 1500, rng),
                     _box_surface((0.65, 0.0, 0.10), (0.10, 0.20, 0.002), 500, rng)])  # top
    up = _box_surface((0.64, 0.0, 0.205), (0.01, 0.14, 0.15), 1500, rng)       # bottom 0.13
    dark = _box_surface((0.62, 0.0, 0.115), (0.03, 0.15, 0.02), 300, rng)      # 0.105-0.125
    stray = _box_surface((0.62, 0.40, 0.115), (0.03, 0.05, 0.02), 100, rng)    # not between
    pts = np.vstack([low, up, dark, stray]).astype(np.float32)
    n0, n1, n2 = len(low), len(low) + len(up), len(low) + len(up) + len(dark)
    members = np.arange(len(pts))
    parts = [members[:n0], members[n0:n1]]
    heights, mid = resting_heights(pts, members, parts, _samples(pts, parts), [0.0, 0.0],
                                  0.02, 60)
    assert abs(heights[1] - 0.13) < 0.005
    assert len(mid) == 1
    idx, support = mid[0]
    assert set(idx.tolist()) == set(range(n1, n2)) and abs(support - 0.10) < 0.005
    # fewer points than a part needs: no object
    assert resting_heights(pts, members, parts, _samples(pts, parts), [0.0, 0.0], 0.02,
                           400)[1] == []

def test_recognition_split_finds_the_cut_two_objects_explain() -> None:
    # a 0.23 m cluster: an 0.11 m can below a 0.12 m box
    def guess(z: float, upper: bool) -> PartGuess | None:
        if upper and z >= 0.105:
            return PartGuess("box", 20, 0.12)
        if not upper and z <= 0.115:
            return PartGuess("can", 15, 0.11)
        return None

    cut = recognition_split(0.0, 0.23, [0.12, 0.11, 0.3], [], guess,
                            min_part_height_m=0.03, tolerance=0.5)
    assert cut is not None and abs(cut[0] - 0.11) < 0.011
    assert (cut[1].name, cut[2].name) == ("box", "can")
    # the same object above and below is no stack
    assert recognition_split(0.0, 0.23, [0.12], [], lambda z, u: PartGuess("box", 9, 0.12),
                             min_part_height_m=0.03, tolerance=0.5) is None


def test_a_verified_name_too_short_for_its_cluster_is_one_end_of_a_stack() -> None:
    # a 0.30 m cluster recognised as a 0.18 m can (the size filter rejected it): the can's
    # features are in the lower part; the object on it shows none
    def guess(z: float, upper: bool) -> PartGuess | None:
        if not upper and z >= 0.17:
            return PartGuess("can", 30, 0.18)
        return None

    can = PartGuess("can", 30, 0.18)
    assert recognition_split(0.0, 0.30, [0.18, 0.12], [], guess, min_part_height_m=0.03,
                             tolerance=0.5) is None  # without the whole's name: no cut
    cut = recognition_split(0.0, 0.30, [0.18, 0.12], [], guess, min_part_height_m=0.03,
                            tolerance=0.5, expected=can)
    assert cut is not None and abs(cut[0] - 0.18) < 1e-9
    assert cut[1] is None and cut[2] is not None and cut[2].name == "can"


def test_the_same_name_at_both_ends_is_one_tall_object() -> None:
    can = PartGuess("can", 30, 0.18)
    assert recognition_split(0.0, 0.30, [0.18], [], lambda z, u: can,
                             min_part_height_m=0.03, tolerance=0.5, expected=can) is None


def test_a_named_other_end_whose_height_fits_is_kept() -> None:
    def guess(z: float, upper: bool) -> PartGuess | None:
        return PartGuess("box", 12, 0.12) if upper else PartGuess("can", 30, 0.18)

    cut = recognition_split(0.0, 0.30, [], [], guess, min_part_height_m=0.03,
                            tolerance=0.5, expected=PartGuess("can", 30, 0.18))
    assert cut is not None and cut[1] is not None and cut[1].name == "box"
    # a name whose height does not fit its part leaves that part unknown
    def short(z: float, upper: bool) -> PartGuess | None:
        return PartGuess("cap", 12, 0.02) if upper else PartGuess("can", 30, 0.18)

    cut = recognition_split(0.0, 0.30, [], [], short, min_part_height_m=0.03,
                            tolerance=0.5, expected=PartGuess("can", 30, 0.18))
    assert cut is not None and cut[1] is None and cut[2] is not None


def test_grouped_range_is_each_groups_nearest_rank_spread_row_by_row() -> None:
    from pipeline.perception.profile import _grouped_range

    rng = np.random.default_rng(3)
    group = rng.integers(0, 6, 500)
    group[group == 4] = 5  # an empty group
    count = np.bincount(group, minlength=8)  # and two empty ones at the end
    values = rng.normal(0, 1, (2, 500))
    got = _grouped_range(group, values, count)
    assert got.shape == (2, 8)
    for k in range(2):
        for g in range(8):
            v = np.sort(values[k, group == g])
            if len(v) == 0:
                assert np.isnan(got[k, g])
                continue
            last = len(v) - 1
            want = v[int(np.ceil((1 - 0.03) * last))] - v[int(np.floor(0.03 * last))]
            assert abs(got[k, g] - want) < 1e-9


def test_a_top_the_border_cuts_off_is_cut_from_the_bottom_only() -> None:
    # a 0.15 m cluster whose top the image cuts off: a 0.11 m can, and 4 cm of a box on it
    # (the box is 0.20 m: far shorter than its object, as the border leaves it)
    # the can's label shows between 0.04 and 0.11 m: a part holding that band is a can
    def guess(z: float, upper: bool) -> PartGuess | None:
        if upper and z <= 0.04:
            return PartGuess("can", 30, 0.11)
        if not upper and z >= 0.11:
            return PartGuess("can", 20, 0.11)
        return None

    can = PartGuess("can", 30, 0.11)
    seen = recognition_split(0.0, 0.15, [0.11], [], guess, min_part_height_m=0.03,
                             tolerance=0.5, expected=can)
    # the top seen: the better end wins, top - h (the can on top, 4 cm of it under)
    assert seen is not None and abs(seen[0] - 0.04) < 1e-9
    cut = recognition_split(0.0, 0.15, [0.11], [], guess, min_part_height_m=0.03,
                            tolerance=0.5, expected=can, top_seen=False)
    assert cut is not None and abs(cut[0] - 0.11) < 1e-9
    assert cut[1] is None and cut[2] is not None and cut[2].name == "can"


def test_an_upper_part_under_the_border_may_be_shorter_than_its_object() -> None:
    def guess(z: float, upper: bool) -> PartGuess | None:
        return PartGuess("box", 12, 0.20) if upper else PartGuess("can", 30, 0.11)

    # 4 cm of a 0.20 m box on a can: only when the top is not seen
    assert recognition_split(0.0, 0.15, [0.11], [], guess, min_part_height_m=0.03,
                             tolerance=0.5) is None
    cut = recognition_split(0.0, 0.15, [0.11], [], guess, min_part_height_m=0.03,
                            tolerance=0.5, top_seen=False)
    assert cut is not None and abs(cut[0] - 0.11) < 1e-9
    assert (cut[1].name, cut[2].name) == ("box", "can")
    # taller than its object by more than the tolerance is no fit, seen or not
    def tall(z: float, upper: bool) -> PartGuess | None:
        return PartGuess("cap", 12, 0.02) if upper else PartGuess("can", 30, 0.11)

    assert recognition_split(0.0, 0.15, [0.11], [], tall, min_part_height_m=0.03,
                             tolerance=0.5, top_seen=False) is None


def test_layers_from_the_sorted_heights_are_the_same() -> None:
    rng = np.random.default_rng(3)
    low = _box_surface((0, 0, 0.05), (0.2, 0.2, 0.1), 2000, rng)
    up = _box_surface((0, 0, 0.15), (0.08, 0.08, 0.1), 1000, rng)
    pts = np.vstack([low, up]).astype(np.float32)
    cfg = PerceptionConfig()
    given = layer_heights(pts, cfg, 0.0, 0.03, np.sort(pts[:, 2]).astype(np.float64))
    assert given == layer_heights(pts, cfg, 0.0, 0.03) and given


def _face(rng, x, y, z, n):
    """``n`` points uniform in the box of the ranges (a range of one value: a plane),
    with 1 mm of noise."""
    lo = np.array([x[0], y[0], z[0]])
    hi = np.array([x[-1], y[-1], z[-1]])
    return rng.uniform(lo, hi, (n, 3)) + rng.normal(0, 0.001, (n, 3))


def _stack_or_pair(set_back: float, up_back: float) -> tuple[np.ndarray, np.ndarray]:
    """A box 6 cm wide (y), front face at x = ``up_back``, from 8 to 20 cm, above a front
    face at x = 0 from 0 to 8 cm (y 0-6 cm), beside which a low face (y 6-15 cm, 8 cm
    tall) lies ``set_back`` behind x = 0, with its top. ``up_back`` > 0, ``set_back`` 0: a
    box on a lying one, wider on one side; ``set_back`` > 0: a low box beside a tall one;
    both 0: either, read as side by side."""
    rng = np.random.default_rng(3)
    upper = np.vstack([_face(rng, (up_back,), (0, 0.06), (0.085, 0.2), 1500),
                       _face(rng, (up_back, 0.05), (0, 0.06), (0.2,), 800)])
    under = _face(rng, (0,), (0, 0.06), (0, 0.08), 1000)
    lower = np.vstack([under, _face(rng, (set_back,), (0.06, 0.15), (0, 0.08), 1500),
                       _face(rng, (set_back, 0.05), (0.06, 0.15), (0.08,), 1200)])
    return upper, lower


def test_a_face_running_on_across_the_cut_is_a_stack_not_side_by_side() -> None:
    upper, lower = _stack_or_pair(0.0, 0.015)  # the lower face ends at the step
    assert side_by_side(upper, lower, 60, 0.02) is None
    for set_back, up_back in ((0.02, 0.0), (0.0, 0.0)):  # two faces; one tall face
        cut = side_by_side(*_stack_or_pair(set_back, up_back), 60, 0.02)
        assert cut is not None and cut.axis == 1 and 0.06 < cut.at < 0.08


def test_a_lid_behind_its_rim_is_the_can_s_top_face() -> None:
    rng = np.random.default_rng(4)
    side = _face(rng, (0,), (0, 0.07), (0.03, 0.13), 800)  # on a table at z = 0.03
    lid = _face(rng, (0, 0.07), (0, 0.07), (0.128,), 250)
    low = _face(rng, (0.1, 0.15), (0, 0.07), (0.03, 0.045), 250)  # a flat box on the table
    high = _face(rng, (0, 0.07), (0.1, 0.17), (0.16,), 250)  # a top face of no part
    pts = np.vstack([side, lid, low, high])
    at = np.cumsum([0, 800, 250, 250, 250])
    parts = [np.arange(at[i], at[i + 1]) for i in range(4)]
    out = join_top_faces(pts, parts, 0.03, 0.02)
    assert len(out) == 3
    assert np.array_equal(out[0], np.arange(0, 1050))
    assert np.array_equal(out[1], parts[2]) and np.array_equal(out[2], parts[3])


def _arc(rng, centre, radius, half_deg, bulge, n, z=(0.0, 0.1)):
    """Points on a vertical circular wall seen from -x: the arc of ``half_deg`` either side
    of the circle's near side (``bulge`` +1, a convex outside) or far side (-1, the
    concave inside of its back)."""
    t = np.radians(rng.uniform(-half_deg, half_deg, n))
    x = centre[0] - bulge * radius * np.cos(t)
    y = centre[1] + radius * np.sin(t)
    return np.column_stack([x, y, rng.uniform(*z, n)])


def test_a_containers_walls_are_one_object_and_two_walls_are_not() -> None:
    """A bowl whose rim the sensor misses: its outside front (bent towards the sensor)
    and its inside back (bent away) are apart by their interior, at the same heights and
    sides: one object (mOSD's learn33 and learn38). Two cans one behind the other (both
    bent towards the sensor) and two boxes' faces (straight) stay two."""
    rng = np.random.default_rng(5)

    def pair(a, b):
        pts = np.vstack([a, b]).astype(np.float32)
        return pts, [np.arange(len(a)), np.arange(len(a), len(pts))]

    bowl = pair(_arc(rng, (0.6, 0.0), 0.09, 60, 1, 1500),
                _arc(rng, (0.6, 0.0), 0.085, 50, -1, 1200, (0.02, 0.1)))
    cans = pair(_arc(rng, (0.6, 0.0), 0.035, 70, 1, 800),
                _arc(rng, (0.68, 0.0), 0.035, 70, 1, 800))
    faces = pair(rng.uniform((0.55, -0.07, 0.0), (0.551, 0.07, 0.1), (800, 3)),
                 rng.uniform((0.62, -0.07, 0.0), (0.621, 0.07, 0.1), (800, 3)))
    for (pts, parts), one in ((bowl, True), (cans, False), (faces, False)):
        merged, _ = merge_nested(pts, parts)
        assert (len(merged) == 1) is one
        assert overlapping_footprints(pts, parts) is one
    # the bowl seen by a camera turned 90 degrees (looking along +y): the same answer
    pts, parts = bowl
    t = pts[:, [1, 0, 2]].copy()
    t[:, 0] *= -1
    assert len(merge_nested(t, parts, view=np.pi / 2)[0]) == 1
    assert overlapping_footprints(t, parts, view=np.pi / 2)
    # the same walls the other way round (the concave one nearer) are no container
    pts, parts = pair(_arc(rng, (0.6, 0.0), 0.085, 50, -1, 1200),
                      _arc(rng, (0.85, 0.0), 0.09, 60, 1, 1500))
    assert len(merge_nested(pts, parts)[0]) == 2
