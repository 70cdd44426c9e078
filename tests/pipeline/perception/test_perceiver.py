from __future__ import annotations

import numpy as np
import pytest

from pipeline.kb import Relation
from pipeline.perception.frame import PerceptionError, SensorBundle
from pipeline.perception.perceiver import UNKNOWN, Perceiver, perceive, perceive_points
from tests.pipeline.perception._scenes import render


def _same_kb(kb, ref) -> None:
    assert [(o.id, o.name, o.categories) for o in kb.objects] == \
        [(o.id, o.name, o.categories) for o in ref.objects]
    for r in Relation:
        assert kb.relations[r] == ref.relations[r], r


@pytest.mark.slow
def test_sample_ids_relations_and_no_wrong_name(table1_bundles, library, table1_kb) -> None:
    frame = perceive(table1_bundles[0], library=library)
    kb = frame.kb
    assert kb.ids == table1_kb.ids
    for r in Relation:
        assert kb.relations[r] == table1_kb.relations[r], r
    for o in kb.objects:  # a name, when given, is Table 1's
        ref = table1_kb.object(o.id)
        assert o.name in (ref.name, UNKNOWN) and o.categories in (ref.categories, ())
    stack = {o.id: o for o in frame.objects}
    assert stack[2].split_by and stack[3].split_by  # the ice tea on the porridge
    assert (stack[2].name, stack[3].name) == ("ice tea", "porridge")
    assert (2, 3) in kb.relations[Relation.ABOVE]
    assert 0.5 < kb.probability(Relation.ABOVE, 2, 3) <= 1.0


@pytest.mark.slow
def test_sample_reproduces_table1(table1_bundles, library, table1_kb) -> None:
    _same_kb(perceive(table1_bundles[0], library=library).kb, table1_kb)


@pytest.mark.slow
def test_tracking_keeps_ids_and_recognises_once(table1_bundles, library, table1_kb) -> None:
    p = Perceiver(library=library)
    first = p.step(table1_bundles[0])
    second = p.step(table1_bundles[1])
    _same_kb(second.kb, first.kb)  # ids, names, categories, relations
    assert {o.id: o.split_by for o in second.objects}[2] == "tracking"  # the stack, re-cut
    recs = {o.id: o.recognition for o in first.objects}
    for o in second.objects:  # the recognition of the first frame, not a new one
        assert o.recognition is recs[o.id]


def test_sample_geometry_without_recognition(table1_bundles, table1_kb) -> None:
    frame = perceive(table1_bundles[0])
    assert frame.frame == "base_link" and frame.plane is not None
    assert abs(frame.plane.height - 0.75) < 0.005 and frame.plane.tilt_deg < 1
    # eight objects, the stack one cluster: seven, all unknown, ids 1..7 in paper order
    assert frame.kb.ids == tuple(range(1, 8))
    assert all(o.name == UNKNOWN for o in frame.kb.objects)
    # the rows: 1-3 behind, 4-7 in front (the paper's 5..8)
    assert frame.kb.related(1, Relation.BEHIND) and not frame.kb.related(4, Relation.BEHIND)
    for o in frame.objects:
        mine = frame.labels == o.id  # its points, and the depth holes it encloses
        assert o.mask[mine].all() and o.points <= mine.sum() <= o.mask.sum()
        assert o.hires_mask is not None and o.hires_mask.any()
        # boxes reach down to the table
        assert abs(o.center[2] - o.size[2] / 2 - 0.75) < 0.01
    assert {r.stage for r in frame.rejections} <= {"clustering", "table"}
    assert set(frame.timings) >= {"back_projection", "table", "clustering", "relations"}


def test_stack_split_by_layers_and_relations() -> None:
    boxes = [((0.80, 0.0, 0.80), (0.16, 0.16, 0.10)),   # wide box on the table
             ((0.80, 0.0, 0.90), (0.07, 0.07, 0.10)),   # narrow box on it
             ((0.80, 0.25, 0.80), (0.08, 0.08, 0.10))]  # another to the left
    bundle, _ = render(boxes)
    frame = perceive(bundle)
    kb = frame.kb
    assert len(kb.objects) == 3, [o.size for o in frame.objects]
    top = max(frame.objects, key=lambda o: o.center[2])
    low = next(o for o in frame.objects if o.id != top.id and abs(o.center[1]) < 0.05)
    assert top.split_by == "layers"
    assert (top.id, low.id) in kb.relations[Relation.ABOVE]
    assert abs(top.size[2] - 0.10) < 0.015 and abs(low.size[2] - 0.10) < 0.015


def test_unorganised_cloud_without_pose() -> None:
    bundle, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10)),
                        ((0.8, 0.2, 0.80), (0.08, 0.08, 0.10))])
    from pipeline.perception.geometry import back_project

    pts = back_project(bundle.depth_m, bundle.camera).reshape(-1, 3)
    order = np.random.default_rng(0).permutation(len(pts))
    frame = perceive_points(pts[order])
    assert frame.frame == "table" and len(frame.kb.objects) == 2
    assert frame.labels.shape == (1, len(pts))
    a, b = frame.kb.ids
    # the frame's x points away from the sensor, y left: the second box is left
    left = {o.id: o.center[1] for o in frame.objects}
    assert ((a, b) in frame.kb.relations[Relation.LEFT]) == (left[a] > left[b])


def _bundle(depth, rgb=None, camera=None) -> SensorBundle:
    good, _ = render([])
    return SensorBundle(0, good.rgb if rgb is None else rgb, depth,
                        good.camera if camera is None else camera, good.camera_to_base)


@pytest.mark.parametrize("value", [0.0, np.nan])
def test_no_valid_depth_gives_an_empty_kb_with_the_reason(value) -> None:
    frame = perceive(_bundle(np.full((480, 640), value, np.float32)))
    assert not frame.kb.objects and "no valid reading" in frame.reason
    assert frame.labels.shape == (480, 640) and not frame.labels.any()


def test_wrong_depth_scale_is_named() -> None:
    good, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10))])
    frame = perceive(_bundle(good.depth_m * 1000))  # millimetres passed as metres
    assert not frame.kb.objects and "depth scale" in frame.reason


def test_no_plane_is_named() -> None:
    rng = np.random.default_rng(0)
    frame = perceive(_bundle(rng.uniform(0.5, 3.0, (480, 640)).astype(np.float32)))
    assert frame.plane is None and not frame.kb.objects
    assert "no horizontal plane" in frame.reason


def test_mismatched_sizes_raise() -> None:
    good, _ = render([])
    with pytest.raises(PerceptionError, match="does not match"):
        perceive(_bundle(good.depth_m[:240]))
    with pytest.raises(PerceptionError, match="colour image"):
        perceive(_bundle(good.depth_m, rgb=good.rgb[:, :320]))


def test_empty_table_is_not_an_error() -> None:
    good, _ = render([])
    frame = perceive(good)
    assert frame.plane is not None and not frame.kb.objects
    assert frame.reason == "no object on the table"


def test_deterministic() -> None:
    bundle, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10))])
    a, b = perceive(bundle), perceive(bundle)
    assert a.kb == b.kb and np.array_equal(a.labels, b.labels)


def _masks_match(frame, inst: np.ndarray, n: int) -> None:
    assert len(frame.objects) == n, [o.size for o in frame.objects]
    for k in range(1, n + 1):  # each box is one object's mask
        truth = inst == k
        best = max((o.mask & truth).sum() / (o.mask | truth).sum() for o in frame.objects)
        assert best >= 0.8, k


@pytest.mark.parametrize("boxes", [
    # a 6 cm box touching the left side of a 10 cm one, fronts and backs flush
    [((0.80, 0.0, 0.80), (0.08, 0.10, 0.10)), ((0.80, 0.09, 0.78), (0.08, 0.08, 0.06))],
    # the same on the right
    [((0.80, 0.0, 0.80), (0.08, 0.10, 0.10)), ((0.80, -0.09, 0.78), (0.08, 0.08, 0.06))],
    # a shallower low box beside a deep tall one, fronts flush
    [((0.80, 0.0, 0.81), (0.10, 0.08, 0.12)), ((0.78, 0.08, 0.775), (0.06, 0.08, 0.05))],
], ids=["left", "right", "shallower"])
def test_two_boxes_side_by_side_are_two_objects(boxes) -> None:
    bundle, inst = render(boxes)
    frame = perceive(bundle)
    _masks_match(frame, inst, 2)
    assert {o.split_by for o in frame.objects} == {"side by side"}
    tall, low = sorted(frame.objects, key=lambda o: -o.size[2])
    assert abs(tall.size[2] - boxes[0][1][2]) < 0.015
    assert abs(low.size[2] - boxes[1][1][2]) < 0.015
    assert not frame.kb.relations[Relation.ABOVE]  # both stand on the table


@pytest.mark.parametrize("boxes", [
    # a small box on a wide one, set back from its front edge and centred
    [((0.80, 0.0, 0.78), (0.16, 0.16, 0.06)), ((0.82, 0.0, 0.86), (0.08, 0.08, 0.10))],
    # a small box in the back-left corner of a wide one (flush on two sides)
    [((0.80, 0.0, 0.78), (0.16, 0.16, 0.06)), ((0.84, 0.04, 0.86), (0.08, 0.08, 0.10))],
], ids=["centred", "corner"])
def test_stacks_stay_stacks(boxes) -> None:
    bundle, inst = render(boxes)
    frame = perceive(bundle)
    _masks_match(frame, inst, 2)
    top, low = sorted(frame.objects, key=lambda o: -o.center[2])
    assert top.split_by == "layers"
    assert (top.id, low.id) in frame.kb.relations[Relation.ABOVE]


def test_a_sliver_is_dropped_and_a_box_beside_it_kept() -> None:
    # a 1.5 cm square post (below min_object_size_m both ways) and a box; the box's sample
    # is wide enough at once, the post's points are all looked at and found narrow
    bundle, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10)),
                        ((0.8, 0.2, 0.78), (0.015, 0.015, 0.06))])
    frame = perceive(bundle)
    assert len(frame.objects) == 1 and abs(frame.objects[0].center[1]) < 0.02
    assert any("both ways" in r.reason for r in frame.rejections), frame.rejections
