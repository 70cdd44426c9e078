"""Every scene input is checked against its documented limit before anything is allocated.

The regression cases of the reliability issue (an object 1,000 m or 50 m tall, a
100,000 x 100,000 Kinect, a 100 kHz camera, id 65,536), a fuzz of random scene files
within and beyond the limits (run in a subprocess under an address-space limit: a clear
error or a correct scene, never a traceback or a large allocation), the same files through
``kejia record --sim``, and the render-memory estimate checked against the measured peak
of real sessions.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim import CATALOGUE, CameraSpec, SceneError, SceneSpec, load_scene
from sim import limits as lim
from sim.source import open_sim_source
from sim.validate import render_memory_bytes

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent

LOAD_ADDRESS_SPACE = 3 * 2**29
"""Address space (1.5 GiB) under which a scene is loaded, validated and rejected: what the
interpreter, numpy and OpenCV map, nothing more (the issue's cases took 1.9 and 24 GB)."""
RENDER_ADDRESS_OVERHEAD = 2**31
"""Address space open3d and its threads reserve beyond the resident memory (2 GiB)."""


def _scene_text(**top: Any) -> str:
    data: dict[str, Any] = {"objects": [{"id": 1, "object": "porridge",
                                         "position": [0.8, 0.0]}]}
    data.update(top)
    return yaml.safe_dump(data)


def _object(**fields: Any) -> dict[str, Any]:
    return _scene_text(objects=[{"id": 1, "object": "porridge", "position": [0.8, 0.0],
                                 **fields}])


# The issue's cases: (scene text, the field named, the value, the limit in the message).
ISSUE_CASES = [
    (_object(size=[0.1, 0.1, 1000]), r"objects\[0\]\.size\[2\]", "1000", "50 m"),
    (_object(size=[0.1, 0.1, 50]), r"objects\[0\] \(id 1, 'porridge'\)\.size", "50.750 m",
     r"ceiling \(room\.height 2\.6 m\)"),
    (_scene_text(sensors={"kinect": {"width": 100000, "height": 100000}}),
     r"sensors\.kinect: width", "100000", "from 1 to 8192"),
    (_scene_text(sensors={"kinect": {"rate_hz": 100000}}), r"sensors\.kinect: rate_hz",
     "100000", "from 0.01 to 120 Hz"),
    (_object(id=65536), r"objects\[0\]\.id", "65536", "from 1 to 65535"),
]


ISSUE_IDS = ["size-1000m", "size-50m", "kinect-100000px", "rate-100kHz", "id-65536"]


@pytest.mark.parametrize(("text", "field", "value", "limit"), ISSUE_CASES, ids=ISSUE_IDS)
def test_the_issue_cases_are_one_line_errors(text: str, field: str, value: str,
                                             limit: str) -> None:
    with pytest.raises(SceneError) as info:
        load_scene(text)
    message = str(info.value)
    assert "\n" not in message
    for part in (field, value, limit):
        assert re.search(part, message), (part, message)


def test_the_last_id_of_the_mask_is_valid() -> None:
    scene = load_scene(_object(id=65535))
    assert scene.ids == (65535,)


@pytest.mark.parametrize(("text", "message"), [
    (_scene_text(room={"size": [60.0, 4.0]}), r"room\.size\[0\] must be from 0 to 50 m"),
    (_scene_text(room={"height": 12.0}), r"room\.height must be from 0 to 10 m"),
    (_scene_text(room={"wall_thickness": 2.0}), r"room\.wall_thickness must be from 0 to 1 m"),
    (_object(size=[0.001, 0.05, 0.1]), r"objects\[0\]\.size\[0\] must be from 0\.005 to 50 m"),
    (_object(size=[0.08, 0.08, 0.1]), None),
    (_object(colors=[[1, 2, 3]] * 17), r"objects\[0\]\.colors: 17 entries, above the limit "
                                       r"of 16"),
    (_object(categories=["x"] * 33), r"categories: 33 entries, above the limit of 32"),
    (_object(name="n" * 201), r"name: 201 characters, above the limit of 200"),
    (_object(texture_seed=-1), r"texture_seed must be an integer from 0 to 4294967295"),
    (_scene_text(sensors={"camera_1394": {"width": 8192, "height": 4096}}),
     r"width x height: 8192 x 4096 = 33554432 pixels, above the limit of 16777216"),
    (_scene_text(sensors={"camera_1394": {"rate_hz": 0.001}}),
     r"sensors\.camera_1394: rate_hz must be from 0\.01 to 120 Hz, got 0\.001"),
    (_scene_text(sensors={"laser": {"rate_hz": 1000}}), r"laser\.rate_hz must be from 0\.01 "
                                                        r"to 100 Hz"),
    (_scene_text(sensors={"laser": {"beams": 20000}}),
     r"laser\.beams must be an integer from 2 to 16384, got 20000"),
    (_scene_text(sensors={"tf_rate_hz": 5000}), r"sensors\.tf_rate_hz must be from 0\.01 to "
                                                r"1000 Hz"),
    (_scene_text(sensors={"kinect": {"depth_range": [0.5, 70.0]}}),
     r"depth_range\[1\] must be from 0 to 65\.535 m"),
    (_scene_text(noise={"edge_width_px": 1000}),
     r"noise\.edge_width_px must be an integer from 0 to 32, got 1000"),
    (_scene_text(dialogue=[{"time_s": 1e6, "speaker": "user", "text": "hi"}]),
     r"dialogue\[0\]: time_s must be from 0 to 86400 s"),
    (_scene_text(dialogue=[{"time_s": 1.0, "speaker": "user", "text": "a" * 10001}]),
     r"text: 10001 characters, above the limit of 10000"),
    (_scene_text(seed=2**63), r"seed must be an integer from 0 to 9223372036854775807"),
    (_scene_text(start_ns=2**62 * 2), r"start_ns \(ns since the epoch\) must be an integer"),
    (_scene_text(description="d" * 10001), r"description: 10001 characters"),
    (_scene_text(table={"height": 10**400}), r"table\.height must be a finite number, got an "
                                             r"integer of 401 digits"),
    (_scene_text(table={"size": [0.6, 1e300]}), r"table\.size\[1\] must be from 0 to 50 m"),
    (_scene_text(objects=[{"id": i + 1, "object": "coke", "position": [0.7, 0.0]}
                          for i in range(1001)]), r"objects: 1001 entries, above the limit "
                                                  r"of 1000"),
])
def test_each_limit_names_the_field_the_value_and_the_limit(text: str,
                                                            message: str | None) -> None:
    if message is None:
        load_scene(text)  # the reference case: within every limit
        return
    with pytest.raises(SceneError, match=message) as info:
        load_scene(text)
    assert "\n" not in str(info.value)


def test_a_stacked_object_wider_than_the_table_is_rejected() -> None:
    text = _scene_text(objects=[
        {"id": 1, "object": "porridge", "position": [0.8, 0.0]},
        {"id": 2, "name": "plank", "categories": ["box"], "shape": "box",
         "size": [0.2, 3.0, 0.01], "position": [0.8, 0.0], "on": 1}])
    with pytest.raises(SceneError, match=r"objects\[1\] \(id 2, 'plank'\)\.size: .* footprint "
                                         r"of 0\.200 x 3\.000 m, larger than the table top"):
        load_scene(text)


@pytest.mark.parametrize(("text", "message"), [
    ("name: deep\nobjects: " + "[" * 5000 + "]" * 5000, "nest(ed too deeply|ing depth)"),
    ('{"objects": ' + "[" * 100000 + "]" * 100000 + "}", "nest(ed too deeply|ing depth)"),
    ("seed: " + "9" * 5000 + "\nobjects: []\n", "not valid YAML/JSON"),
    ("LARGE", "characters, above the limit of 16777216 for a scene"),
    ("objects: []\n1: 2\nb: 3\n", r"unknown field\(s\) 'b', 1"),
    ("table: 0\nobjects: []\n", "table must be a mapping, got int"),
], ids=["yaml-nesting", "json-nesting", "huge-int", "large", "int-key", "not-a-mapping"])
def test_hostile_texts_are_clear_errors(text: str, message: str) -> None:
    if text == "LARGE":
        text = "objects: []\nx" + "x" * lim.MAX_SCENE_FILE_BYTES + ": 1\n"
    with pytest.raises(SceneError, match=message) as info:
        load_scene(text)
    assert "\n" not in str(info.value)


def test_a_long_one_line_name_is_no_file() -> None:
    with pytest.raises(SceneError, match="no scene file"):
        load_scene("x" * 5000)


def test_hostile_files_are_clear_errors(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.truncate(lim.MAX_SCENE_FILE_BYTES + 1)
    with pytest.raises(SceneError, match="larger than the limit of 16777216 bytes"):
        load_scene(big)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: caf\xe9\nobjects: []\n")
    with pytest.raises(SceneError, match="not UTF-8"):
        load_scene(latin)


def test_the_limits_table_documents_every_limit() -> None:
    doc = (REPO / "docs" / "scene-spec.md").read_text()
    section = doc[doc.index("## Limits"):]
    for name in lim.__all__:
        if name.startswith(("MAX_", "MIN_")):
            value = getattr(lim, name)
            assert f"`{name}`" in section, name
            row = next(line for line in section.splitlines() if f"`{name}`" in line)
            shown = row.split("|")[2].strip()
            assert float(re.sub(r"[^0-9.e+-]", "", shown.split()[0])) == pytest.approx(
                _in_doc_units(name, value)), (name, shown)


def _in_doc_units(name: str, value: float) -> float:
    if name in ("MAX_RENDER_BYTES",):
        return value / 2**30  # GiB
    if name == "MAX_SCENE_FILE_BYTES":
        return value / 2**20  # MiB
    return value


# ------------------------------------------------------------------------- memory

def _small_cameras(scene: SceneSpec, kinect: tuple[int, int], camera: tuple[int, int]
                   ) -> SceneSpec:
    def sized(c: CameraSpec, w: int, h: int) -> CameraSpec:
        return replace(c, width=w, height=h, fx=c.fx * w / c.width, fy=c.fy * h / c.height,
                       cx=(w - 1) / 2, cy=(h - 1) / 2)

    rig = scene.sensors
    return replace(scene, sensors=replace(rig, kinect=sized(rig.kinect, *kinect),
                                          camera_1394=sized(rig.camera_1394, *camera)))


def test_the_memory_estimate_grows_with_images_textures_and_supersampling() -> None:
    table1 = load_scene("table1")
    base = render_memory_bytes(table1)
    assert base < lim.MAX_RENDER_BYTES
    assert render_memory_bytes(_small_cameras(table1, (1280, 960), (1280, 960))) > base
    assert render_memory_bytes(table1, 2, 2) > base
    fewer = table1.without_objects(table1.ids[:4])
    assert render_memory_bytes(fewer) < base


def test_supersampling_beyond_the_memory_bound_is_refused_before_rendering() -> None:
    scene = _small_cameras(load_scene("table1"), (640, 480), (4096, 4096))
    assert render_memory_bytes(scene) <= lim.MAX_RENDER_BYTES
    with pytest.raises(SceneError, match=r"rendering would take about .* GiB, above the limit "
                                         r"of 3 GiB .*supersampling 1 and 2"):
        open_sim_source(scene, camera1394_supersample=2)


@pytest.mark.parametrize(("rates", "message"), [
    ("kinect=1000", r"rates: kinect: rate_hz must be from 0\.01 to 120 Hz, got 1000"),
    ("laser=500", r"rates: laser: laser\.rate_hz must be from 0\.01 to 100 Hz"),
    ("tf=0.0001", r"rates: tf: sensors\.tf_rate_hz must be from 0\.01 to 1000 Hz"),
])
def test_source_rates_are_held_to_the_same_limits(rates: str, message: str) -> None:
    from recorder.errors import SourceError

    with pytest.raises(SourceError, match=message):
        open_sim_source("table1", rates=rates)


def test_prerendering_is_bounded_before_rendering() -> None:
    from recorder.errors import SourceError

    with pytest.raises(SourceError, match=r"prerender: 1000 frames take 4\.9 GiB, above the "
                                          r"limit of 3 GiB"):
        open_sim_source("table1").prerender(1000)


def test_a_duration_beyond_the_int64_capture_times_is_refused() -> None:
    from recorder.errors import SourceError

    source = open_sim_source("table1")
    assert source.end_ns(math.inf) is None
    with pytest.raises(SourceError, match=r"duration 1e\+12 s is beyond the limit of "
                                          r"\d+ s"):
        source.end_ns(1e12)


def _peak_bytes() -> int:
    """This process's peak resident memory since its exec (``VmHWM``); ``ru_maxrss`` is not
    it: Linux keeps the forking parent's peak (a large pytest process) across exec."""
    with open("/proc/self/status") as status:
        kib = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
    return kib * 1024


_SESSION_SCRIPT = """
import json, resource, sys
from dataclasses import replace
sys.path.insert(0, {here!r})
from test_limits import _peak_bytes, _small_cameras
from sim import ObjectSpec, SimSource, load_scene
from sim.validate import render_memory_bytes
scene = _small_cameras(load_scene("table1"), {kinect!r}, {camera!r})
if {tall!r}:
    tall = ObjectSpec(id=99, name="tall box", categories=("box",), shape="box",
                      size=(0.05, 0.3, {tall!r}), position=(0.95, 0.33))
    scene = scene.with_objects((*scene.objects, tall))
estimate = render_memory_bytes(scene)
resource.setrlimit(resource.RLIMIT_AS, (estimate + {overhead}, estimate + {overhead}))
n = sum(1 for _ in SimSource(scene).samples(0.2))
print(json.dumps({{"estimate": estimate, "samples": n,
                  "peak": _peak_bytes()}}))
"""


def _session_peak(kinect: tuple[int, int], camera: tuple[int, int], tall: float = 0.0
                  ) -> dict[str, int]:
    script = _SESSION_SCRIPT.format(here=str(HERE), kinect=kinect, camera=camera, tall=tall,
                                    overhead=RENDER_ADDRESS_OVERHEAD)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=600, cwd=REPO)
    assert out.returncode == 0, out.stderr[-2000:]
    result: dict[str, int] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


@pytest.mark.slow
def test_a_session_stays_under_its_memory_estimate() -> None:
    r = _session_peak((80, 60), (160, 120))
    assert r["samples"] > 10
    assert r["peak"] <= r["estimate"] <= lim.MAX_RENDER_BYTES


@pytest.mark.slow
def test_large_images_and_textures_stay_under_the_memory_estimate() -> None:
    # the per-pixel and per-texel terms dominate here: 4.9 MP of 1394 camera, 1.2 MP of
    # Kinect and a 0.3 x 1.2 m label (2.3 M texels)
    r = _session_peak((1280, 960), (2560, 1920), tall=1.2)
    assert r["peak"] <= r["estimate"] <= lim.MAX_RENDER_BYTES


# --------------------------------------------------------------------------- the fuzz

_NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1e6, 1e6),
    st.integers(-10, 10**6),
    st.sampled_from([0, 0.004, 0.005, 0.3, 1.0, 2.6, 10.0, 50.0, 50.1, 65535, 65536, 1e300]),
)
_JUNK = st.one_of(st.none(), st.text(max_size=5), st.booleans(), st.lists(st.integers(),
                                                                         max_size=3))
_MAYBE_NUMBER = st.one_of(_NUMBER, _NUMBER, _NUMBER, _JUNK)


def _vec(n: int) -> st.SearchStrategy[Any]:
    return st.one_of(st.lists(_NUMBER, min_size=n, max_size=n), _JUNK)


_SIDE = st.one_of(st.integers(-5, 10), st.sampled_from([320, 640, 8192, 8193, 100000]),
                  _JUNK)
_CAMERA = st.fixed_dictionaries({}, optional={
    "width": _SIDE, "height": _SIDE, "rate_hz": _MAYBE_NUMBER, "fx": _MAYBE_NUMBER,
    "depth_range": _vec(2)})
_OBJECT = st.fixed_dictionaries(
    {"id": st.one_of(st.integers(-2, 70000), st.sampled_from([1, 2, 3, 65535, 65536]), _JUNK),
     "object": st.sampled_from(sorted(CATALOGUE)),
     "position": st.one_of(st.tuples(st.floats(0.4, 1.2), st.floats(-0.6, 0.6)).map(list),
                           _vec(2))},
    optional={"size": _vec(3), "on": st.one_of(st.integers(0, 4), st.none()),
              "yaw": _MAYBE_NUMBER, "texture_seed": st.one_of(st.integers(-3, 2**40), _JUNK),
              "colors": st.lists(st.lists(st.integers(-1, 300), min_size=3, max_size=3),
                                 max_size=20)})
_SCENE = st.fixed_dictionaries(
    {"objects": st.lists(_OBJECT, max_size=5)},
    optional={
        "seed": st.one_of(st.integers(-1, 2**70), _JUNK),
        "start_ns": st.one_of(st.integers(-1, 2**66), _JUNK),
        "table": st.fixed_dictionaries({}, optional={"size": _vec(2), "height": _MAYBE_NUMBER,
                                                     "center": _vec(2)}),
        "room": st.fixed_dictionaries({}, optional={"size": _vec(2), "height": _MAYBE_NUMBER,
                                                    "wall_thickness": _MAYBE_NUMBER}),
        "sensors": st.fixed_dictionaries({}, optional={
            "kinect": _CAMERA, "camera_1394": _CAMERA, "tf_rate_hz": _MAYBE_NUMBER,
            "laser": st.fixed_dictionaries({}, optional={
                "beams": st.one_of(st.integers(-1, 10**6), _JUNK), "rate_hz": _MAYBE_NUMBER,
                "fov_deg": _MAYBE_NUMBER})}),
        "noise": st.fixed_dictionaries({}, optional={
            "edge_width_px": st.one_of(st.integers(-1, 10**4), _JUNK),
            "depth_quantum_m": _MAYBE_NUMBER}),
        "dialogue": st.lists(st.fixed_dictionaries(
            {"time_s": _MAYBE_NUMBER, "speaker": st.sampled_from(["user", "robot", "x"]),
             "text": st.text(max_size=20)}), max_size=3),
    })


def _check_scene_file(data: dict[str, Any], as_json: bool) -> None:
    """One random scene file: a one-line SceneError, or a scene within every limit."""
    text = json.dumps(data) if as_json else yaml.safe_dump(data)
    try:
        scene = load_scene(text)
    except SceneError as err:
        assert str(err) and "\n" not in str(err)
        return
    assert render_memory_bytes(scene) <= lim.MAX_RENDER_BYTES
    assert all(1 <= i <= lim.MAX_OBJECT_ID for i in scene.ids)
    rig = scene.sensors
    for cam in (rig.kinect, rig.camera_1394):
        assert cam.width * cam.height <= lim.MAX_IMAGE_PIXELS
        assert lim.MIN_RATE_HZ <= cam.rate_hz <= lim.MAX_CAMERA_RATE_HZ
    assert all(o.top_z <= scene.room.height + 1e-6 for o in scene.resolved_objects())
    assert SceneSpec.loads(scene.dumps()) == scene
    assert not math.isnan(scene.table.height)


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=list(HealthCheck))
@given(data=_SCENE, as_json=st.booleans())
def _fuzz_scene_files(data: dict[str, Any], as_json: bool) -> None:
    _check_scene_file(data, as_json)


_FUZZ_SCRIPT = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
sys.path.insert(0, {here!r})
from test_limits import _fuzz_scene_files, _peak_bytes
_fuzz_scene_files()
print(_peak_bytes())
"""


@pytest.mark.slow
def test_random_scene_files_are_errors_or_valid_scenes_within_bounded_memory() -> None:
    script = _FUZZ_SCRIPT.format(limit=LOAD_ADDRESS_SPACE, here=str(HERE))
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=600, cwd=REPO)
    assert out.returncode == 0, out.stderr[-4000:]
    assert int(out.stdout.strip().splitlines()[-1]) < LOAD_ADDRESS_SPACE


# ----------------------------------------------------------------- through the CLI

_RECORD_SCRIPT = """
import contextlib, io, json, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
from kejia.cli import main
results = []
for scene_file, out in {runs!r}:
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["record", "--sim", scene_file, "--duration", "0.1", "--quiet", "-o", out])
    results.append((rc, err.getvalue()))
print(json.dumps(results))
"""


def test_kejia_record_reports_the_issue_cases(tmp_path: Path) -> None:
    runs = []
    for name, (text, *_) in zip(ISSUE_IDS, ISSUE_CASES, strict=True):
        scene_file = tmp_path / f"{name}.yaml"
        scene_file.write_text(text)
        runs.append((str(scene_file), str(tmp_path / f"{name}.mcap")))
    script = _RECORD_SCRIPT.format(limit=LOAD_ADDRESS_SPACE, runs=runs)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       timeout=300, cwd=REPO)
    assert r.returncode == 0, r.stderr[-4000:]
    results = json.loads(r.stdout.strip().splitlines()[-1])
    for (scene_file, out), (rc, stderr), (_, field, value, limit) in zip(
            runs, results, ISSUE_CASES, strict=True):
        assert rc == 1, stderr
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("kejia record: error: "), stderr
        assert scene_file in lines[0]
        for part in (field, value, limit):
            assert re.search(part, lines[0]), (part, lines[0])
        assert not Path(out).exists()
