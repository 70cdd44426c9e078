"""The embedded sample: kejia demo on it, its lookup, its regeneration."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from recorder import topics
from replay.reader import open_recording
from tests.conftest import RECORDINGS, REPO
from tests.recorder.samples_eq import assert_same

SAMPLE = RECORDINGS / "table1.mcap"
_RENDERED = {topics.KINECT_RGB, topics.KINECT_DEPTH, topics.CAMERA1394_IMAGE, topics.LASER_SCAN,
             topics.SIM_GROUND_TRUTH, topics.SIM_INSTANCE_MASK}


def test_demo_command_runs_on_the_sample() -> None:
    out = subprocess.run([sys.executable, "-m", "kejia", "demo"], capture_output=True,
                         text=True, check=True, cwd=REPO).stdout
    assert "knowledge base from perception (8 objects)" in out  # perception by default
    assert "(the same objects and relations as the ground truth's KB)" in out
    assert "you want the porridge" in out
    assert "give(3,7)" in out
    assert "solver: asp: horizon 8 (lower bound 8)" in out


def test_demo_finds_the_sample_or_says_where_it_looked(tmp_path: Path) -> None:
    from replay.sample import SampleNotFoundError, sample_recording

    assert sample_recording(env={}, cwd=tmp_path) == RECORDINGS / "table1.mcap"
    (tmp_path / "recordings").mkdir()
    (tmp_path / "recordings" / "table1.mcap").write_bytes(b"x")
    assert sample_recording(env={}, cwd=tmp_path) == tmp_path / "recordings" / "table1.mcap"
    assert sample_recording(env={"KEJIA_RECORDINGS": str(RECORDINGS)}, cwd=tmp_path) == (
        RECORDINGS / "table1.mcap")
    try:
        sample_recording("absent.mcap", env={}, cwd=tmp_path)
    except SampleNotFoundError as err:
        assert "KEJIA_RECORDINGS" in str(err) and str(tmp_path / "recordings") in str(err)
    else:
        raise AssertionError("a missing sample must be an error")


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


@pytest.mark.slow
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
