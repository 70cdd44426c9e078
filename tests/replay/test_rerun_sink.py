"""The rerun view of the sample, read back: every entity with its count, valid, reproducible."""

from __future__ import annotations

import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from replay.player import recording_summary
from replay.reader import open_recording
from replay.rerun_sink import FRAME_TIMELINE, LOG_TIMELINE, CameraView, FrameIndex
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"
RERUN = Path(sys.executable).parent / "rerun"


def _rows(path: Path) -> tuple[Counter[str], list[Any]]:
    """Rows per entity path of the recording store, and its chunks."""
    from rerun.chunk import RrdReader

    rows: Counter[str] = Counter()
    chunks = list(RrdReader(path).stream())
    for c in chunks:
        rows[c.entity_path] += c.num_rows
    return rows, chunks


@pytest.fixture(scope="module")
def views(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Any]:
    from replay.rerun_view import write_rrd

    folder = tmp_path_factory.mktemp("rrd")
    a, b = folder / "a.rrd", folder / "b.rrd"
    run = write_rrd([SAMPLE], a, timings=False)
    write_rrd([SAMPLE], b, timings=False)
    return a, b, run


@pytest.fixture(scope="module")
def counts() -> dict[str, int]:
    with open_recording(SAMPLE) as rec:
        summary = recording_summary(rec)
    assert summary is not None
    return dict(summary.counts)


@pytest.mark.slow
def test_every_entity_is_there_with_the_expected_count(views: tuple[Path, Path, Any],
                                                      counts: dict[str, int]) -> None:
    a, _, run = views
    rows, _ = _rows(a)
    summary = run.result
    turns = sum(1 for o in summary.outputs if type(o).__name__ == "DialogueOutput")
    plans = [o for o in summary.outputs if type(o).__name__ == "PlanOutput"]
    kbs = [o for o in summary.outputs if type(o).__name__ == "KBOutput"]
    assert turns == 3 and len(plans) == 1 and len(kbs) == 1
    steps = len(plans[0].plan.steps)
    kinect = "/world/base_link/kinect_rgb"
    expected = {
        # sensors: one row per recorded message
        f"{kinect}/rgb": counts["/kinect/rgb"],
        f"{kinect}/depth": counts["/kinect/depth"],
        "/world/base_link/camera1394/image": counts["/camera1394/image"],
        "/world/base_link/laser/scan": counts["/laser/scan"],
        "/dialogue/log": counts["/dialogue"],
        "/world/base_link/ground_truth": counts["/sim/ground_truth"],
        # the camera frames: a transform per /tf message and a pinhole per calibration
        kinect: counts["/tf"] + counts["/kinect/calibration"],
        "/world/base_link/camera1394": counts["/tf"] + counts["/camera1394/calibration"],
        "/world/base_link/laser": counts["/tf"],
        # perception of the one frame the turn schedule perceives (the scene stands still)
        "/world/base_link/perception/cloud": 1,
        "/world/base_link/perception/table": 1,
        "/world/base_link/perception/objects": 1,
        f"{kinect}/rgb/recognition": 1,
        "/world/base_link/camera1394/image/recognition": 1,
        # the KB, language, dialogue and the plan
        "/kb/graph": len(kbs),
        "/kb/table": len(kbs),
        "/world/base_link/kb": len(kbs),
        "/language/parse": turns,
        "/language/grounding": turns,
        "/world/base_link/grounding": turns,
        f"{kinect}/rgb/grounding": turns,
        "/world/base_link/camera1394/image/grounding": turns,
        "/dialogue/robot": turns,
        "/dialogue/state": turns,
        "/planning/plan": 1,
        "/planning/steps": steps,
        "/world/base_link/plan": steps,
    }
    for path, n in expected.items():
        assert rows[path] == n, f"{path}: {rows[path]} rows, expected {n}"
    for rel in kbs[0].kb.relations:
        assert rows[f"/kb/graph/{rel}"] == 1
    assert rows["/perception/rejected"] >= 1  # the sample has unknown objects
    assert not [p for p in rows if p.startswith("/timings")]  # timings=False
    # what the logger says it logged is what the file holds
    for path, n in run.counts.items():
        assert rows["/" + path] == n, path


@pytest.mark.slow
def test_times_are_the_recordings_and_every_row_has_both_timelines(
        views: tuple[Path, Path, Any]) -> None:
    a, _, _ = views
    _, chunks = _rows(a)
    with open_recording(SAMPLE) as rec:
        summary = recording_summary(rec)
    assert summary is not None and summary.start_ns is not None and summary.end_ns is not None
    temporal = [c for c in chunks if not c.is_static and not c.entity_path.startswith(
        ("/view", "/container", "/viewport"))]
    assert temporal
    for c in temporal:
        names = set(c.timeline_names)
        assert LOG_TIMELINE in names, c.entity_path
        if c.entity_path != "/planning/steps":
            assert FRAME_TIMELINE in names, c.entity_path
        times = c.to_record_batch().column(LOG_TIMELINE).cast("int64").to_numpy()
        # the recording's log time, never the wall clock
        assert times.min() >= summary.start_ns and times.max() <= summary.end_ns


@pytest.mark.slow
def test_rrd_verifies_and_two_runs_compare_equal(views: tuple[Path, Path, Any]) -> None:
    a, b, _ = views
    verify = subprocess.run([str(RERUN), "rrd", "verify", str(a)], capture_output=True,
                            text=True, check=False)
    assert verify.returncode == 0, verify.stderr
    same = subprocess.run([str(RERUN), "rrd", "compare", "--unordered", str(a), str(b)],
                          capture_output=True, text=True, check=False)
    assert same.returncode == 0, same.stderr[-2000:]


def test_frame_index_is_the_latest_kinect_frame() -> None:
    idx = FrameIndex([100, 200, 300])
    assert [idx.at(t) for t in (0, 100, 199, 200, 1000)] == [0, 0, 0, 1, 2]


def test_a_box_projects_into_the_image_where_it_stands_and_not_behind() -> None:
    k = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    cam = CameraView("img", k, 640, 480, np.eye(4))  # camera = base frame, z forward
    x0, y0, x1, y1 = cam.project_box((0.0, 0.0, 2.0), (0.2, 0.2, 0.2))
    assert x0 < 320 < x1 and y0 < 240 < y1
    assert abs((x1 - x0) - 500 * 0.2 / 1.9) < 1  # the near face spans 0.2 m at 1.9 m
    assert cam.project_box((0.0, 0.0, -2.0), (0.2, 0.2, 0.2)) is None
    assert cam.project_box((50.0, 0.0, 2.0), (0.2, 0.2, 0.2)) is None  # off the image


def test_recording_id_depends_on_the_input(tmp_path: Path) -> None:
    from replay.rerun_sink import recording_id

    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    a.write_bytes(b"one")
    b.write_bytes(b"two")
    assert recording_id([str(a)], {"k": 1}) == recording_id([str(a)], {"k": 1})
    assert recording_id([str(a)]) != recording_id([str(b)])
    assert recording_id([str(a)], {"k": 1}) != recording_id([str(a)], {"k": 2})


def test_the_registry_makes_a_rerun_sink_that_logs_kb_grounding_and_skips(
        tmp_path: Path) -> None:
    from pipeline.kb import KBObject, KnowledgeBase, Relation
    from replay.outputs import GroundingOutput, KBOutput, SkipOutput
    from replay.rerun_sink import RerunSink, new_stream
    from replay.sinks import make_sink

    kb = KnowledgeBase.create(
        [KBObject(1, "ice tea", ("drink",), (0.9, 0.0, 0.9), (0.07, 0.08, 0.12)),
         KBObject(2, "porridge", ("food",), (0.9, 0.0, 0.8), (0.08, 0.08, 0.1))],
        {Relation.ABOVE: [(1, 2)]})
    stream = new_stream("00000000-0000-0000-0000-000000000001")
    out = tmp_path / "s.rrd"
    stream.save(str(out))
    sink = make_sink("rerun", stream)
    assert isinstance(sink, RerunSink)
    sink.write(KBOutput(10, 10, "ground-truth", kb))
    sink.write(GroundingOutput(20, 20, 1, "lambda x. food(x)", (2,)))
    sink.write(SkipOutput(30, 30, "recognition", "no library"))
    sink.close(None)
    stream.disconnect()
    rows, _ = _rows(out)
    assert rows["/kb/graph"] == 1
    assert rows["/kb/graph/above"] == 1 and rows["/kb/graph/below"] == 1  # closed
    assert rows["/language/grounding"] == 1 and rows["/world/base_link/grounding"] == 1
    assert rows["/replay/log"] == 1
    assert sink.counts["world/base_link/grounding"] == 1
