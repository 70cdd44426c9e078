"""The scene model: file round trips, catalogue references, poses and every validation error."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim import (
    CATALOGUE,
    PAPER_OBJECTS,
    DialogueLine,
    ObjectSpec,
    Pose,
    SceneError,
    SceneSpec,
    Shape,
    SimError,
    Speaker,
    TableSpec,
    builtin_scene_names,
    load_scene,
)
from sim.world import footprints_overlap

MINIMAL = """
name: mini
objects:
  - {id: 1, object: coke, position: [0.7, 0.1]}
  - {id: 2, object: porridge, position: [0.7, -0.1]}
  - {id: 3, object: ice tea, position: [0.7, -0.1], on: 2}
"""


@pytest.fixture(scope="module")
def table1() -> SceneSpec:
    return load_scene("table1")


def _raw(**changes: object) -> dict:
    data = {"name": "t", "objects": [
        {"id": 1, "object": "coke", "position": [0.7, 0.1]},
        {"id": 2, "object": "porridge", "position": [0.7, -0.1]},
    ]}
    data.update(changes)
    return data


# ------------------------------------------------------------------ round trips
@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_table1_round_trips_through_text(table1: SceneSpec, fmt: str) -> None:
    assert load_scene(table1.dumps(fmt)) == table1


def test_round_trip_through_a_file(tmp_path: Path, table1: SceneSpec) -> None:
    path = tmp_path / "scene.yaml"
    path.write_text(table1.dumps())
    assert load_scene(path) == table1
    assert load_scene(str(path)) == table1


def test_dump_is_deterministic_text(table1: SceneSpec) -> None:
    assert table1.dumps() == load_scene(table1.dumps()).dumps()


def test_edited_scene_round_trips(table1: SceneSpec) -> None:
    moved = table1.with_objects(
        replace(o, position=(o.position[0], o.position[1] + 0.001), yaw=0.3,
                texture_seed=7, specular=True) if o.id == 5 else o
        for o in table1.objects)
    back = load_scene(moved.dumps())
    assert back == moved and back != table1


def test_builtin_scene_by_name() -> None:
    assert {"table1", "clutter"} <= set(builtin_scene_names())
    for name in builtin_scene_names():
        scene = load_scene(name)
        assert scene.name == name and scene.objects and scene.dialogue
        assert scene.dialogue[-1].time_s <= 5.0
        assert load_scene(scene.dumps(compact=True)) == scene
    scene = load_scene("table1")
    assert scene.name == "table1"
    assert [o.name for o in sorted(scene.objects, key=lambda o: o.id)] == list(PAPER_OBJECTS)


def test_catalogue_reference_fills_in_the_model() -> None:
    scene = load_scene(MINIMAL)
    coke = scene.object(1)
    model = CATALOGUE["coke"]
    assert (coke.name, coke.categories, coke.shape, coke.size, coke.colors, coke.specular) == (
        model.name, model.categories, model.shape, model.size, model.colors, model.specular)


def test_explicit_fields_override_the_catalogue() -> None:
    scene = SceneSpec.from_json_dict(_raw(objects=[
        {"id": 4, "object": "Ice_Tea", "name": "lemon tea", "size": [0.07, 0.07, 0.1],
         "position": [0.7, 0.0], "yaw_deg": 90}]))
    o = scene.object(4)
    assert o.name == "lemon tea" and o.categories == ("drink", "box")
    assert o.size == (0.07, 0.07, 0.1) and math.isclose(o.yaw, math.pi / 2)


def test_object_without_catalogue() -> None:
    scene = SceneSpec.from_json_dict(_raw(objects=[
        {"id": 9, "name": "mug", "categories": ["cup"], "shape": "can",
         "size": [0.08, 0.08, 0.1], "position": [0.7, 0.0], "colors": [[10, 20, 30]]}]))
    assert scene.object(9).shape is Shape.CAN


def test_yaml_on_key_is_not_a_boolean() -> None:
    assert load_scene(MINIMAL).object(3).on == 2


def test_defaults_are_sensible() -> None:
    scene = load_scene(MINIMAL)
    k = scene.sensors.kinect
    assert (k.width, k.height, k.fx, k.fy, k.cx, k.cy) == (640, 480, 525.0, 525.0, 319.5, 239.5)
    assert (scene.sensors.camera_1394.width, scene.sensors.camera_1394.height) == (1280, 960)
    laser = scene.sensors.laser
    assert (laser.fov_deg, laser.beams, laser.rate_hz) == (270.0, 1081, 40.0)
    assert math.isclose(laser.angle_increment, math.radians(0.25))
    assert 0.25 <= laser.pose.position[2] <= 0.35
    assert math.isclose(scene.table.height, 0.75)
    n = scene.noise
    assert math.isclose(float(n.depth_sigma(1.0)), 1.425e-3)
    assert math.isclose(float(n.depth_sigma(2.0)) / float(n.depth_sigma(1.0)), 4.0)
    assert scene.start_ns > 0


# ------------------------------------------------------------------ geometry
def test_resolved_poses_stack_on_the_table(table1: SceneSpec) -> None:
    res = {r.id: r for r in table1.resolved_objects()}
    h = table1.table.height
    porridge, ice_tea = res[3], res[2]
    assert math.isclose(porridge.bottom_z, h)
    assert math.isclose(ice_tea.bottom_z, porridge.top_z)
    assert math.isclose(ice_tea.position[2], h + porridge.size[2] + ice_tea.size[2] / 2)
    assert ice_tea.to_ground_truth().supported_by == 3
    m = ice_tea.matrix()
    assert np.allclose(m[:3, 3], ice_tea.position) and np.allclose(m[:3, :3], np.eye(3))


def test_resolved_yaw_and_aabb() -> None:
    o = ObjectSpec.from_model("cereal", 1, (0.8, 0.0), yaw=math.pi / 2)
    scene = SceneSpec("yaw", (o,))
    (r,) = scene.resolved_objects()
    assert np.allclose(r.matrix()[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    lo, hi = r.aabb()
    assert np.allclose(np.subtract(hi, lo), (o.size[1], o.size[0], o.size[2]))


def test_deep_stack_resolves_in_any_order() -> None:
    objs = (ObjectSpec.from_model("porridge", 3, (0.8, 0.0), on=2),
            ObjectSpec.from_model("porridge", 2, (0.8, 0.0), on=1),
            ObjectSpec.from_model("porridge", 1, (0.8, 0.0)))
    res = {r.id: r for r in SceneSpec("stack", objs).resolved_objects()}
    assert math.isclose(res[3].bottom_z, 0.75 + 2 * 0.11)


def test_pose_helpers() -> None:
    p = Pose.look_at((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
    r = p.matrix()[:3, :3]
    assert np.allclose(r[:, 2], [1, 0, 0])  # optical z along the view
    assert np.allclose(r[:, 0], [0, -1, 0])  # image x to the robot's right
    assert np.allclose(r[:, 1], [0, 0, -1])  # image y down
    assert np.allclose(Pose.from_rpy((0, 0, 1), (0, 0, 0), optical=True).matrix()[:3, :3], r)
    q = Pose.from_matrix(p.matrix())
    assert np.allclose(q.matrix(), p.matrix())


def test_camera_sees_the_table(table1: SceneSpec) -> None:
    cam = table1.sensors.kinect
    world_to_cam = np.linalg.inv(cam.pose.matrix())
    for r in table1.resolved_objects():
        p = world_to_cam @ np.array([*r.position, 1.0])
        u = cam.fx * p[0] / p[2] + cam.cx
        v = cam.fy * p[1] / p[2] + cam.cy
        assert p[2] > cam.depth_range[0]  # type: ignore[index]
        assert 0 <= u < cam.width and 0 <= v < cam.height


def test_footprints_overlap() -> None:
    a = ObjectSpec.from_model("milk", 1, (0.8, 0.0))
    touching = ObjectSpec.from_model("milk", 2, (0.8, a.size[1]))
    assert not footprints_overlap(a, touching)
    assert footprints_overlap(a, replace(touching, position=(0.8, a.size[1] - 0.001)))
    # a rotated box: its corner reaches further than its half size
    turned = replace(touching, yaw=math.pi / 4)
    assert footprints_overlap(a, turned)
    can = ObjectSpec.from_model("coke", 3, (0.8 + a.size[0] / 2 + 0.033, 0.0))
    assert not footprints_overlap(a, can)
    assert footprints_overlap(a, replace(can, position=(0.8 + a.size[0] / 2 + 0.03, 0.0)))


# ------------------------------------------------------------------ validation errors
@pytest.mark.parametrize(("data", "message"), [
    (_raw(objects=[{"id": 1, "name": "x", "categories": ["a"], "shape": "sphere",
                    "size": [0.1, 0.1, 0.1], "position": [0.7, 0]}]),
     r"objects\[0\]\.shape: unknown shape 'sphere'"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0]},
                   {"id": 2, "object": "coke", "position": [0.7, 0.03]}]),
     r"objects\[0\] \(id 1, 'coke'\) and objects\[1\] \(id 2, 'coke'\) overlap"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0], "on": 5}]),
     r"objects\[0\] \(id 1, 'coke'\)\.on: there is no object with id 5"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0], "on": 2},
                   {"id": 2, "object": "soup", "position": [0.7, 0.0], "on": 1}]),
     r"stacking cycle 1 -> 2 -> 1"),
    (_raw(objects=[{"id": 1, "object": "water", "position": [0.7, 0.0]},
                   {"id": 2, "object": "coke", "position": [0.7, 0.0], "on": 1}]),
     r"objects\[1\] \(id 2, 'coke'\)\.on: object 1 is a bottle"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0], "on": 1}]),
     r"objects\[0\]\.on: an object cannot stand on itself"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [2.0, 0.0]}]),
     r"objects\[0\] \(id 1, 'coke'\)\.position: .* off the table top"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.52, 0.0]}]),
     r"objects\[0\] \(id 1, 'coke'\)\.position: .* off the table top"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0]},
                   {"id": 2, "object": "soup", "position": [0.7, 0.06], "on": 1}]),
     r"objects\[1\] \(id 2, 'soup'\)\.position: its centre .* not over the top of object 1"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0]},
                   {"id": 1, "object": "soup", "position": [0.7, 0.2]}]),
     r"objects\[1\] \(id 1, 'soup'\)\.id: duplicate id 1"),
    (_raw(objects=[{"id": 1, "object": "nutella", "position": [0.7, 0.0]}]),
     r"objects\[0\]\.object: no object 'nutella' in the catalogue"),
    (_raw(objects=[{"id": 1, "object": "coke", "positon": [0.7, 0.0]}]),
     r"objects\[0\]\.position is required"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0], "colour": [1, 2, 3]}]),
     r"objects\[0\]: unknown field\(s\) 'colour'"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7]}]),
     r"objects\[0\]\.position must be a list of 2 numbers"),
    (_raw(objects=[{"id": 0, "object": "coke", "position": [0.7, 0.0]}]),
     r"objects\[0\]\.id must be an integer from 1 to 65535, got 0"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0],
                    "size": [0.05, 0.06, 0.1]}]),
     r"objects\[0\]\.size: a can needs size \(diameter, diameter, height\)"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0],
                    "size": [0.05, 0.05, -0.1]}]),
     r"objects\[0\]\.size must be > 0"),
    (_raw(objects=[{"id": 1, "object": "coke", "position": [0.7, 0.0],
                    "colors": [[300, 0, 0]]}]),
     r"objects\[0\]\.colors\[0\] must be \[r, g, b\]"),
    (_raw(table={"height": -1}), r"table\.height must be > 0"),
    (_raw(table={"hieght": 0.7}), r"table: unknown field\(s\) 'hieght'"),
    (_raw(table={"center": [0.0, 0.0]}), r"table stands on the robot"),
    (_raw(room={"size": [1.0, 1.0]}), r"table top is not inside the room"),
    (_raw(noise={"dark_dropout": 1.5}), r"noise\.dark_dropout is a probability"),
    (_raw(noise={"enabled": "yes"}), r"noise\.enabled must be true or false"),
    (_raw(lighting={"direction": [0, 0, 0]}), r"lighting\.direction must not be the zero"),
    (_raw(sensors={"kinect": {"width": 0}}),
     r"sensors\.kinect: width must be an integer from 1 to 8192, got 0"),
    (_raw(sensors={"kinect": {"position": [0, 0, 1], "rotation": [0, 0, 0, 2]}}),
     r"sensors\.kinect: rotation must be a unit quaternion"),
    (_raw(sensors={"kinect": {"position": [0, 0, 1], "look_at": [1, 0, 1], "rpy": [0, 0, 0]}}),
     r"give only one of"),
    (_raw(sensors={"laser": {"position": [0, 0, 0.3], "look_at": [1, 0, 0]}}),
     r"sensors\.laser\.look_at is for cameras"),
    (_raw(sensors={"laser": {"beams": 1}}),
     r"sensors\.laser: laser\.beams must be an integer from 2 to 16384, got 1"),
    (_raw(dialogue=[{"time_s": 1.0, "speaker": "alien", "text": "hi"}]),
     r"dialogue\[0\]: speaker must be 'user' or 'robot'"),
    (_raw(dialogue=[{"time_s": 1.0, "speaker": "user", "text": "hi", "confidence": 2}]),
     r"dialogue\[0\]: confidence must be in \[0, 1\]"),
    (_raw(dialogue=[{"time_s": 2.0, "speaker": "user", "text": "a"},
                    {"time_s": 1.0, "speaker": "robot", "text": "b"}]),
     r"dialogue\[1\]\.time_s 1\.0 is earlier"),
    (_raw(format="kejia.scene/9"), r"format: unsupported scene format"),
    (_raw(seed=-1), r"seed must be an integer from 0 to 9223372036854775807, got -1"),
    (_raw(extra=1), r"unknown field\(s\) 'extra'"),
])
def test_validation_names_the_field(data: dict, message: str) -> None:
    with pytest.raises(SceneError, match=message):
        SceneSpec.from_json_dict(data)


def test_scene_error_is_a_sim_error() -> None:
    assert issubclass(SceneError, SimError)


def test_constructing_an_invalid_scene_in_code_fails() -> None:
    a = ObjectSpec.from_model("coke", 1, (0.7, 0.0))
    with pytest.raises(SceneError, match="overlap"):
        SceneSpec("bad", (a, replace(a, id=2)))
    with pytest.raises(SceneError, match="off the table"):
        SceneSpec("bad", (a,), table=TableSpec(center=(1.5, 0.0)))


def test_bad_sources_of_scene_text(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match=r"no scene file 'nosuch\.yaml'.*built-in: .*table1"):
        load_scene("nosuch.yaml")
    with pytest.raises(SceneError, match="cannot read scene file"):
        load_scene(tmp_path)  # a directory
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects: [\n")
    with pytest.raises(SceneError, match=r"bad\.yaml: not valid YAML"):
        load_scene(bad)
    with pytest.raises(SceneError, match="must be a mapping"):
        load_scene("- 1\n- 2\n")


def test_table1_dialogue_is_the_papers_table3(table1: SceneSpec) -> None:
    lines = table1.dialogue
    assert [d.speaker for d in lines] == [Speaker.USER, Speaker.ROBOT] * 3
    assert lines[0].text == "Tell me what objects are on the table?"
    assert lines[2].text == "I want food"
    assert lines[4].text == "The food is below a box"
    assert "porridge" in lines[5].text
    assert lines[-1].time_s <= 5.0
    assert all(d.confidence == 1.0 for d in lines if d.speaker is Speaker.ROBOT)
    assert all(0 < d.confidence < 1 for d in lines if d.speaker is Speaker.USER)
    assert lines[1].capture_ns(table1.start_ns) == table1.start_ns + 1_000_000_000


def test_dialogue_line_speaker_is_normalised() -> None:
    assert DialogueLine(0.0, "robot", "hello").speaker is Speaker.ROBOT  # type: ignore[arg-type]


def test_to_json_dict_is_plain_data(table1: SceneSpec) -> None:
    import json

    # issue 15: this test asserted nothing. Plain data: JSON round-trips it unchanged (no
    # numpy scalars, no tuples of objects), and it reads back as the same scene
    data = table1.to_json_dict()
    assert json.loads(json.dumps(data)) == data
    assert SceneSpec.from_json_dict(json.loads(json.dumps(data))) == table1


def test_the_documented_example_loads() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "scene-spec.md").read_text()
    start = doc.index("## A full example")
    block = doc[doc.index("```yaml\n", start) + len("```yaml\n"):]
    block = block[:block.index("```")]
    scene = load_scene(block)
    assert scene.name == "kitchen-demo" and len(scene.objects) == 5
    assert scene.object(3).on == 2 and scene.object(4).name == "stout"
    assert scene.object(4).dark and math.isclose(scene.object(3).yaw, math.radians(10))
    assert scene.sensors.camera_1394.pose != load_scene(MINIMAL).sensors.camera_1394.pose
    assert load_scene(scene.dumps()) == scene


def test_editing_helpers(table1: SceneSpec) -> None:
    water = table1.object(6)
    moved = table1.with_object(replace(water, position=(0.62, 0.35)))
    assert moved.object(6).position == (0.62, 0.35) and moved.ids == table1.ids
    held = table1.without_objects([2])  # ice tea lifted off the porridge
    assert 2 not in held.ids and len(held.objects) == 7
    with pytest.raises(SceneError, match=r"\.on: there is no object with id 3"):
        table1.without_objects([3])  # the ice tea would float
    with pytest.raises(SceneError, match="no object with id 42"):
        table1.without_objects([42])
    extra = table1.with_object(ObjectSpec.from_model("coke", 9, (0.75, -0.4)))
    assert extra.ids[-1] == 9


def test_lists_in_code_compare_equal_to_tuples() -> None:
    a = ObjectSpec(1, "x", ["a"], "box", [0.1, 0.1, 0.1], [0.7, 0.0],  # type: ignore[arg-type]
                   colors=[[1, 2, 3]])  # type: ignore[list-item]
    b = ObjectSpec(1, "x", ("a",), Shape.BOX, (0.1, 0.1, 0.1), (0.7, 0.0), colors=((1, 2, 3),))
    assert a == b and hash(a) == hash(b)


_text = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=30).filter(
    lambda t: t.strip() != "")


@settings(max_examples=40, deadline=None)
@given(name=_text, obj_name=_text, line=_text, seed=st.integers(0, 2**63 - 1),
       conf=st.floats(0, 1), t=st.floats(0, 1e4), x=st.floats(0.55, 1.05), y=st.floats(-0.45, 0.45))
def test_round_trip_property(name: str, obj_name: str, line: str, seed: int, conf: float,
                             t: float, x: float, y: float) -> None:
    scene = SceneSpec(name, (ObjectSpec.from_model("coke", 1, (x, y), name=obj_name),),
                      seed=seed, dialogue=(DialogueLine(t, Speaker.USER, line, conf),))
    for fmt in ("yaml", "json"):
        assert load_scene(scene.dumps(fmt)) == scene


@pytest.mark.parametrize("fmt", ["yaml", "json"])
def test_compact_dump_round_trips(table1: SceneSpec, fmt: str) -> None:
    from sim.generate import random_scene

    text = table1.dumps(fmt, compact=True)
    assert load_scene(text) == table1
    assert "object: porridge" in text or '"object": "porridge"' in text
    assert "noise" not in text and "sensors" not in text  # all defaults
    assert len(text) < len(table1.dumps(fmt)) / 3
    edited = table1.with_object(replace(table1.object(6), name="still water", yaw=0.1))
    edited = replace(edited, noise=replace(edited.noise, rgb_sigma=5.0),
                     sensors=replace(edited.sensors, tf_rate_hz=2.0))
    assert load_scene(edited.dumps(fmt, compact=True)) == edited
    for seed in range(5):
        scene = random_scene(seed, 12)
        assert load_scene(scene.dumps(fmt, compact=True)) == scene


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"categories": "drink"}, "categories must be non-empty strings"),
    ({"yaw": "north"}, "yaw must be 1 finite number"),
    ({"yaw": math.inf}, "yaw must be 1 finite number"),
    ({"position": (0.7, math.nan)}, "position must be 2 finite number"),
    ({"texture_seed": 1.5}, "texture_seed must be an integer"),
    ({"on": True}, "on must be an object id"),
])
def test_object_spec_checks_its_fields(kwargs: dict, message: str) -> None:
    fields = dict(id=1, name="x", categories=("a",), shape=Shape.BOX, size=(0.1, 0.1, 0.1),
                  position=(0.7, 0.0))
    fields.update(kwargs)
    with pytest.raises(SceneError, match=message):
        ObjectSpec(**fields)  # type: ignore[arg-type]
