"""The ``sim`` source: schedule, determinism, and realism of the Table 1 session's sensors."""

from __future__ import annotations

import hashlib
import math
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from recorder.errors import SourceError
from recorder.samples import CameraInfo, ColorImage, DepthImage, GroundTruth, LaserScan, Transforms
from recorder.sources import Source, open_source
from recorder.topics import (
    CAMERA1394_IMAGE,
    DIALOGUE,
    KINECT_CALIBRATION,
    KINECT_DEPTH,
    KINECT_RGB,
    LASER_SCAN,
    SIM_GROUND_TRUTH,
    TF,
)
from sim import CameraSpec, SceneSpec, load_scene
from sim import noise as nz
from sim.sensors import PinholeCamera
from sim.source import TOPIC_ORDER, SimSource, open_sim_source


@pytest.fixture(scope="module")
def table1() -> SceneSpec:
    return load_scene("table1")


@pytest.fixture(scope="module")
def session(table1: SceneSpec) -> SimSource:
    """The full-resolution Table 1 session (rendered once for the module)."""
    return SimSource(table1)


def _shrink(cam: CameraSpec, factor: int) -> CameraSpec:
    return replace(cam, width=cam.width // factor, height=cam.height // factor,
                   fx=cam.fx / factor, fy=cam.fy / factor, cx=(cam.cx + 0.5) / factor - 0.5,
                   cy=(cam.cy + 0.5) / factor - 0.5)


def _small(scene: SceneSpec) -> SceneSpec:
    """The same session with 4x smaller camera images (cheap to render)."""
    rig = scene.sensors
    return replace(scene, sensors=replace(rig, kinect=_shrink(rig.kinect, 4),
                                          camera_1394=_shrink(rig.camera_1394, 4)))


def _digest(source: SimSource, duration_s: float) -> str:
    h = hashlib.sha256()
    for topic, s in source.samples(duration_s):
        h.update(topic.encode())
        h.update(str(s.capture_ns).encode())
        for attr in ("data", "ranges", "intensities", "instance_mask"):
            if hasattr(s, attr):
                h.update(getattr(s, attr).tobytes())
    return h.hexdigest()


# ----------------------------------------------------------------------------- the source


def test_registered_and_implements_the_protocol(table1: SceneSpec, tmp_path: Path) -> None:
    by_name = open_source("sim", scene="table1", seed=3)
    assert isinstance(by_name, Source) and isinstance(by_name, SimSource)
    assert by_name.seed == 3 and by_name.scene == table1
    assert open_source("sim").scene.name == "table1"

    path = tmp_path / "mine.yaml"
    path.write_text(replace(table1, name="mine").dumps())
    assert open_sim_source(str(path)).scene.name == "mine"
    assert open_sim_source(table1).seed == table1.seed
    md = by_name.metadata
    assert md["robot"] == "KeJia (simulated)" and md["scene"] == "table1"
    assert md["seed"] == "3" and md["session"] and md["software"].startswith("kejia")
    assert md["scene_sha256"] == open_source("sim").metadata["scene_sha256"]
    other = open_sim_source(replace(table1, name="other")).metadata["scene_sha256"]
    assert other != md["scene_sha256"] and len(other) == 64


def test_bad_options_are_source_errors(table1: SceneSpec) -> None:
    with pytest.raises(SourceError, match="no-such-scene"):
        open_source("sim", scene="no-such-scene")
    with pytest.raises(SourceError, match="seed"):
        open_source("sim", scene=table1, seed=-1)
    with pytest.raises(SourceError, match="colour"):
        open_source("sim", scene=table1, colour="red")
    with pytest.raises(SourceError, match="duration"):
        list(SimSource(table1).samples(-1.0))
    with pytest.raises(SourceError, match="supersample"):
        SimSource(table1, kinect_supersample=0)


def test_schedule_rates_order_and_start(session: SimSource, table1: SceneSpec) -> None:
    sched = list(session.schedule(2.0))
    counts = Counter(topic for _, topic, _ in sched)
    rig = table1.sensors
    assert counts[KINECT_RGB] == counts[KINECT_DEPTH] == counts[SIM_GROUND_TRUTH] == 60
    assert counts[CAMERA1394_IMAGE] == 30 and counts[LASER_SCAN] == 80
    assert counts[TF] == round(2 * rig.tf_rate_hz) and counts[KINECT_CALIBRATION] == 2
    assert counts[DIALOGUE] == sum(1 for d in table1.dialogue if d.time_s < 2.0)
    keys = [(t, TOPIC_ORDER.index(topic)) for t, topic, _ in sched]
    assert keys == sorted(keys)
    assert sched[0][0] == table1.start_ns and sched[0][1] == TF
    assert all(t < table1.start_ns + 2 * 10**9 for t, _, _ in sched)
    kinect_times = [t for t, topic, _ in sched if topic == KINECT_RGB]
    assert kinect_times[1] - kinect_times[0] == 33_333_333
    assert kinect_times[3] - kinect_times[0] == 100_000_000  # exact, no drift
    laser_times = [t for t, topic, _ in sched if topic == LASER_SCAN]
    assert set(np.diff(laser_times).tolist()) == {25_000_000}
    assert list(session.schedule(0.0)) == []


def test_dialogue_and_static_topics(session: SimSource, table1: SceneSpec) -> None:
    turns = [s for topic, s in _static_samples(session, 10.0) if topic == DIALOGUE]
    assert [t.text for t in turns] == [d.text for d in table1.dialogue]
    assert [t.capture_ns for t in turns] == [d.capture_ns(table1.start_ns) for d in
                                             table1.dialogue]
    assert turns[0].speaker == "user" and turns[1].speaker == "robot"
    assert turns[0].confidence == pytest.approx(table1.dialogue[0].confidence)
    tf = session.transforms(0)
    assert isinstance(tf, Transforms) and tf.capture_ns == table1.start_ns
    assert {t.child_frame_id for t in tf.transforms} == {"kinect_rgb", "camera1394", "laser"}
    assert {t.parent_frame_id for t in tf.transforms} == {"base_link"}
    kin = next(t for t in tf.transforms if t.child_frame_id == "kinect_rgb")
    assert kin.translation == pytest.approx(table1.sensors.kinect.pose.position)
    cal = session.kinect_calibration(0)
    assert isinstance(cal, CameraInfo) and (cal.width, cal.height) == (640, 480)
    assert cal.k == table1.sensors.kinect.k and cal.frame_id == "kinect_rgb"
    assert session.camera1394_calibration(1).capture_ns == table1.start_ns + 10**9


def _static_samples(source: SimSource, duration_s: float):
    for _, topic, i in source.schedule(duration_s):
        if topic in (DIALOGUE, TF, KINECT_CALIBRATION):
            yield topic, source.sample(topic, i)


def test_same_seed_same_bytes_other_seed_other_bytes(table1: SceneSpec) -> None:
    small = _small(table1)
    a = _digest(SimSource(small), 0.3)
    b = _digest(SimSource(small), 0.3)
    c = _digest(SimSource(small, seed=table1.seed + 1), 0.3)
    assert a == b
    assert a != c


def test_frames_do_not_depend_on_production_order(table1: SceneSpec) -> None:
    small = _small(table1)
    direct = SimSource(small)
    rgb5, depth5, _ = direct.kinect_frame(5)
    laser5 = direct.laser_scan(5)
    sequential = SimSource(small)
    for i in range(5):
        sequential.kinect_frame(i)
        sequential.laser_scan(i)
    rgb, depth, _ = sequential.kinect_frame(5)
    np.testing.assert_array_equal(rgb.data, rgb5.data)
    np.testing.assert_array_equal(depth.data, depth5.data)
    np.testing.assert_array_equal(sequential.laser_scan(5).ranges, laser5.ranges)
    assert not np.array_equal(direct.kinect_frame(6)[1].data, depth5.data)


def test_full_resolution_kinect_is_reproducible(session: SimSource, table1: SceneSpec) -> None:
    again = SimSource(table1)
    a, b = session.kinect_frame(2), again.kinect_frame(2)
    for x, y in zip(a[:2], b[:2], strict=True):
        assert hashlib.sha256(x.data.tobytes()).digest() == hashlib.sha256(
            y.data.tobytes()).digest()


def test_prerendered_frames_cycle_with_true_capture_times(table1: SceneSpec) -> None:
    src = SimSource(_small(table1))
    pre = src.prerender(3)
    live = list(src.schedule(0.5))
    replayed = list(pre.samples(0.5))
    assert [(topic, s.capture_ns) for topic, s in replayed] == [(topic, t) for t, topic, _ in
                                                                 live]
    kin = [s for topic, s in replayed if topic == KINECT_DEPTH]
    assert kin[3].data is kin[0].data and kin[1].data is not kin[0].data
    assert pre.metadata["prerendered_frames"] == "3"


# ----------------------------------------------------------------------------- realism


def test_sample_types_shapes_and_frames(session: SimSource) -> None:
    rgb, depth, gt = session.kinect_frame(0)
    assert isinstance(rgb, ColorImage) and rgb.data.shape == (480, 640, 3)
    assert rgb.data.dtype == np.uint8 and rgb.frame_id == "kinect_rgb"
    assert isinstance(depth, DepthImage) and depth.data.shape == (480, 640)
    assert depth.data.dtype == np.uint16 and depth.frame_id == "kinect_rgb"
    assert isinstance(gt, GroundTruth) and gt.instance_mask.shape == (480, 640)
    assert gt.instance_mask.dtype == np.uint16
    assert [o.id for o in gt.objects] == list(range(1, 9))
    assert rgb.capture_ns == depth.capture_ns == gt.capture_ns
    scan = session.laser_scan(0)
    assert isinstance(scan, LaserScan) and scan.ranges.shape == (1081,)
    assert scan.ranges.dtype == np.float32 and scan.intensities.shape == (1081,)
    assert scan.angle_min == pytest.approx(-math.radians(135))
    assert scan.angle_min + 1080 * scan.angle_increment == pytest.approx(math.radians(135))


def _table_top_depth(scene: SceneSpec) -> np.ndarray:
    """Analytic z-depth of the table top's plane for every Kinect pixel (nan off the top)."""
    spec = scene.sensors.kinect
    cam = PinholeCamera.from_spec(spec)
    m = spec.pose.matrix()
    d = cam.ray_directions().astype(float) @ m[:3, :3].T
    o = m[:3, 3]
    t = (scene.table.height - o[2]) / d[..., 2]
    p = o + d * t[..., None]
    (x0, x1), (y0, y1) = scene.table.x_range, scene.table.y_range
    inside = (t > 0) & (p[..., 0] > x0 + 0.01) & (p[..., 0] < x1 - 0.01) \
        & (p[..., 1] > y0 + 0.01) & (p[..., 1] < y1 - 0.01)
    return np.where(inside, t, np.nan)


def test_table_top_depth_matches_the_geometry(session: SimSource, table1: SceneSpec) -> None:
    base = session.kinect_base()
    expected = _table_top_depth(table1)
    # pixels that see the table top itself (not an object standing on it)
    top = np.isfinite(expected) & (np.abs(base.render.depth - expected) < 1e-3)
    assert top.sum() > 50_000
    depth = np.stack([session.kinect_frame(i)[1].data for i in range(4)]).astype(float)
    valid = (depth > 0) & top
    assert valid.sum() / (4 * top.sum()) > 0.9  # the table top is mostly measured
    err = (depth - expected * 1000.0)[valid]
    z = np.broadcast_to(expected, depth.shape)[valid]
    sigma_mm = 1000 * np.sqrt((table1.noise.depth_sigma_coeff * z * z) ** 2
                              + (table1.noise.depth_step_coeff * z * z) ** 2 / 12 + 1e-6 / 12)
    assert abs(float(np.median(err))) < 0.5
    # the spread is the modelled one (robust estimate: the rim of the top, seen at grazing
    # incidence, and edge pixels carry much larger errors, as on a real Kinect)
    robust_sigma = float(np.median(np.abs(err / sigma_mm))) / 0.6745
    assert robust_sigma == pytest.approx(1.0, abs=0.2)
    assert float(np.mean(np.abs(err) > 5 * sigma_mm + 1)) < 0.005


def test_missing_depth_concentrates_at_edges_and_on_the_shadow_side(session: SimSource) -> None:
    base = session.kinect_base()
    edges = nz.depth_edges(base.render.depth, 0.03, 2) > 0
    frames = np.stack([session.kinect_frame(i)[1].data for i in range(3)])
    missing = frames == 0
    in_range = np.isfinite(base.render.depth) & (base.render.depth < 4.4)
    rate_edge = missing[:, edges & in_range].mean()
    rate_flat = missing[:, ~edges & in_range].mean()
    assert rate_edge > 5 * rate_flat
    # no reading where the projector's pattern does not reach or the infrared camera does
    # not see: the projector is 5 cm right of the colour camera, the infrared camera 2.5 cm
    # left of it, so the wider shadow falls left of the objects, a narrower one right
    shadow = np.isinf(base.depth.z) & np.isfinite(base.render.depth)
    assert shadow.sum() > 2000
    assert missing[:, shadow].mean() > 0.95  # (the lateral noise moves its border a little)
    mask = base.instance
    left = right = 0
    for k in range(1, 9):
        ys, xs = np.nonzero(mask == k)
        for y in np.unique(ys):
            row = xs[ys == y]
            x0, x1 = row.min(), row.max()
            left += int(shadow[y, max(0, x0 - 8):x0].sum())
            right += int(shadow[y, x1 + 1:x1 + 9].sum())
    assert left > 1.3 * right > 0


def test_instance_mask_matches_the_objects(session: SimSource, table1: SceneSpec) -> None:
    base = session.kinect_base()
    mask, pts = base.instance, base.render.points
    spec = table1.sensors.kinect
    cam = PinholeCamera.from_spec(spec)
    world_to_cam = np.linalg.inv(spec.pose.matrix())
    for obj in table1.resolved_objects():
        k = obj.spec.id
        sel = mask == k
        assert sel.sum() > 150, f"object {k} is (almost) invisible"
        lo, hi = (np.asarray(v) for v in obj.aabb())
        inside = np.all((pts[sel] >= lo - 1e-3) & (pts[sel] <= hi + 1e-3), axis=-1)
        assert inside.all(), f"mask of object {k} covers points outside it"
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        uv = cam.project(corners @ world_to_cam[:3, :3].T + world_to_cam[:3, 3])
        ys, xs = np.nonzero(sel)
        assert xs.min() >= uv[:, 0].min() - 1 and xs.max() <= uv[:, 0].max() + 1
        assert ys.min() >= uv[:, 1].min() - 1 and ys.max() <= uv[:, 1].max() + 1
    _, _, gt = session.kinect_frame(0)
    np.testing.assert_array_equal(gt.instance_mask, mask)


def test_laser_sees_the_four_table_legs(session: SimSource, table1: SceneSpec) -> None:
    scan = session.laser_scan(0)
    pose = table1.sensors.laser.pose
    to_laser = np.linalg.inv(pose.matrix())
    angles = scan.angle_min + np.arange(len(scan.ranges)) * scan.angle_increment
    half = table1.table.leg_size / 2
    for lx, ly in table1.table.leg_centers():
        local = to_laser[:3, :3] @ np.array([lx, ly, pose.position[2]]) + to_laser[:3, 3]
        bearing = math.atan2(local[1], local[0])
        dist = math.hypot(local[0], local[1])
        near = np.abs(angles - bearing) < math.radians(0.5)
        assert np.isfinite(scan.ranges[near]).any()
        best = float(np.nanmin(np.where(np.isfinite(scan.ranges[near]), scan.ranges[near],
                                        np.nan)))
        assert dist - half * math.sqrt(2) - 0.04 < best < dist + 0.04, (lx, ly)
    # straight ahead, under the table top, the beam reaches the front wall
    ahead = scan.ranges[np.argmin(np.abs(angles))]
    wall = table1.room.x_range[1] - pose.position[0]
    assert ahead == pytest.approx(wall, abs=0.05)


def test_camera1394_image_shows_the_objects(session: SimSource, table1: SceneSpec) -> None:
    img = session.camera1394_frame(0)
    assert img.data.shape == (960, 1280, 3) and img.data.dtype == np.uint8
    assert img.frame_id == "camera1394"
    spec = table1.sensors.camera_1394
    quarter = PinholeCamera.from_spec(_shrink(spec, 4))
    mask = session.renderer.render_camera(quarter, spec.pose, 1).instance
    full = np.kron(mask, np.ones((4, 4), np.uint16))
    assert set(np.unique(mask).tolist()) == set(range(9))
    for k in range(1, 9):
        sel = full == k
        px = img.data[sel].astype(float)
        assert px.std(axis=0).mean() > 10, f"object {k} shows no label detail"
        # against the background right around it (table, wall or floor)
        ys, xs = np.nonzero(sel)
        y0, y1, x0, x1 = ys.min() - 30, ys.max() + 30, xs.min() - 30, xs.max() + 30
        around = np.zeros_like(sel)
        around[max(0, y0):y1, max(0, x0):x1] = True
        around &= full == 0
        bg = img.data[around].astype(float).mean(axis=0)
        far = float((np.abs(px - bg).max(axis=1) > 40).mean())
        assert far > 0.4, f"object {k} hardly stands out from its background"


def test_text_options_and_topic_selection(table1: SceneSpec) -> None:
    src = open_sim_source("table1", seed="4", kinect_supersample="1",  # type: ignore[arg-type]
                          topics="/kinect/depth, /dialogue")
    assert src.seed == 4
    assert {topic for _, topic, _ in src.schedule(2.0)} == {KINECT_DEPTH, DIALOGUE}
    with pytest.raises(SourceError, match="seed must be an integer"):
        open_sim_source("table1", seed="four")  # type: ignore[arg-type]
    with pytest.raises(SourceError, match="/no/such"):
        SimSource(table1, topics=["/no/such"])


_DIGEST_SCRIPT = """
import hashlib, os, sys
from dataclasses import replace
sys.path.insert(0, {tests!r})
if hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {{min(os.sched_getaffinity(0))}})  # one CPU: one render thread
from test_source import _digest, _small
from sim import SimSource, load_scene
print(_digest(SimSource(_small(load_scene("table1"))), 0.3))
"""


def test_same_bytes_in_another_process_on_one_cpu(table1: SceneSpec) -> None:
    import subprocess
    import sys

    here = _digest(SimSource(_small(table1)), 0.3)
    script = _DIGEST_SCRIPT.format(tests=str(Path(__file__).resolve().parent))
    repo = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, timeout=300, cwd=repo)
    assert out.stdout.strip() == here
