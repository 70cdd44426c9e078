from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning import Goal
from recorder import topics
from replay.reader import open_recording
from replay.walkthrough import walk
from tests.conftest import RECORDINGS, REPO
from tests.recorder.samples_eq import assert_same

SAMPLE = RECORDINGS / "table1.mcap"
_RENDERED = {topics.KINECT_RGB, topics.KINECT_DEPTH, topics.CAMERA1394_IMAGE, topics.LASER_SCAN,
             topics.SIM_GROUND_TRUTH, topics.SIM_INSTANCE_MASK}


def test_sample_walkthrough_reproduces_the_papers_example(table1_kb: KnowledgeBase) -> None:
    with open_recording(SAMPLE) as rec:
        result = walk(rec, goal=Goal.GIVE)
    assert {r: result.kb.pairs(r) for r in Relation} == {r: table1_kb.pairs(r) for r in Relation}
    replies = [ex.reply for ex in result.exchanges]
    assert [ex.user.text for ex in result.exchanges] == [
        "Tell me what objects are on the table?", "I want food", "The food is below a box"]
    assert replies[0].candidates == frozenset(range(1, 9))
    assert replies[1].candidates == {3, 8}
    assert replies[2].goal is not None and replies[2].goal.object_id == 3
    assert "porridge" in replies[2].text
    assert result.plan is not None
    assert str(result.plan).endswith("grasp(3,6), give(3,7)")
    assert set(result.plan.moved) == {2, 6, 7}


def test_hold_goal_gives_the_seven_step_plan() -> None:
    with open_recording(SAMPLE) as rec:
        result = walk(rec, goal=Goal.HOLD)
    assert result.plan is not None and len(result.plan) == 7


def test_demo_command_runs_on_the_sample() -> None:
    out = subprocess.run([sys.executable, "-m", "kejia", "demo"], capture_output=True,
                         text=True, check=True, cwd=REPO).stdout
    assert "you want the porridge" in out
    assert "give(3,7)" in out


def _messages(path: Path) -> tuple[list[tuple[str, int, int, Any]], Any]:
    with open_recording(path) as rec:
        return [(m.topic, m.log_ns, m.publish_ns, m.sample) for m in rec.messages()], rec.metadata


def _assert_sensor_close(topic: str, a: Any, b: Any) -> None:
    """Rendered sensor data agree within the cross-CPU tolerance of recordings/README.md."""
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if not isinstance(x, np.ndarray):
            assert x == y, (topic, f.name, x, y)
            continue
        assert x.shape == y.shape and x.dtype == y.dtype, (topic, f.name)
        if x.dtype == np.float32:  # laser ranges: float rounding only
            assert np.allclose(x, y, rtol=0, atol=1e-5, equal_nan=True), (topic, f.name)
        else:  # images: a few pixels at edges may flip
            differ = np.any(x != y, axis=-1) if x.ndim == 3 else x != y
            assert differ.mean() <= 0.005, (topic, f.name, differ.mean())


def test_sample_regenerates(tmp_path: Path) -> None:
    """``recordings/regenerate.sh`` remakes the sample: byte-identical on the machine that made
    it; elsewhere every message, time and metadata record equal, and the rendered sensor
    data within float rounding (numpy and Embree pick SIMD kernels by CPU)."""
    kejia = Path(sys.executable).parent / "kejia"  # the console script of this environment
    subprocess.run(["bash", str(RECORDINGS / "regenerate.sh"), str(tmp_path)], check=True,
                   env={**os.environ, "KEJIA": str(kejia)})
    remade = tmp_path / "table1.mcap"
    if remade.read_bytes() == SAMPLE.read_bytes():
        return
    got, got_meta = _messages(remade)
    want, want_meta = _messages(SAMPLE)
    assert got_meta == want_meta
    assert [m[:3] for m in got] == [m[:3] for m in want]
    for (topic, _, _, a), (_, _, _, b) in zip(got, want, strict=True):
        if topic in _RENDERED:
            _assert_sensor_close(topic, a, b)
        else:
            assert_same(a, b)
