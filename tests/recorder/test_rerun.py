"""rerun 0.41's ``rerun mcap check`` and ``rerun mcap convert`` accept a full recording."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from recorder.logformat import CodecOptions
from recorder.record import record
from recorder.topics import DIALOGUE_LOG, SIM_INSTANCE_MASK, TOPICS, ImageCodec
from recorder.writer import FixedLatency, RecorderOptions

from . import synthetic as S

RERUN = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    out = []
    for codecs in (CodecOptions(), CodecOptions(rgb=ImageCodec.JPEG, depth=ImageCodec.PNG)):
        path = tmp_path_factory.mktemp("rerun") / f"{codecs.rgb}-{codecs.depth}.mcap"
        opts = RecorderOptions(clock=FixedLatency(), codecs=codecs,
                               mirrors=frozenset({DIALOGUE_LOG, SIM_INSTANCE_MASK}))
        record(S.SyntheticSource(kinect_hz=5), path, 2.1, opts)
        out.append(path)
    return out


def _rerun(*args: str) -> subprocess.CompletedProcess[str]:
    assert RERUN is not None
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    return subprocess.run([RERUN, *args], capture_output=True, text=True, timeout=120,
                          env=env, check=False)


@pytest.mark.skipif(RERUN is None, reason="the rerun binary is not installed")
def test_rerun_mcap_check_accepts_every_topic(recordings: list[Path]) -> None:
    for path in recordings:
        result = _rerun("mcap", "check", "--full", str(path))
        assert result.returncode == 0, result.stdout + result.stderr
        rows = [line.split() for line in result.stdout.splitlines()
                if line.split()[:1] == ["ok"] or line.split()[:1] == ["error"]]
        seen = {row[3] for row in rows}
        # everything the synthetic source writes (the replay topics come later)
        expected = {t for t, s in TOPICS.items() if s.sample_type is not None or s.mirror_of}
        assert seen == expected, result.stdout
        assert all(row[0] == "ok" for row in rows), result.stdout


@pytest.mark.skipif(RERUN is None, reason="the rerun binary is not installed")
def test_rerun_mcap_convert_writes_an_rrd(recordings: list[Path], tmp_path: Path) -> None:
    for path in recordings:
        rrd = tmp_path / (path.stem + ".rrd")
        result = _rerun("mcap", "convert", str(path), "-o", str(rrd))
        assert result.returncode == 0, result.stderr
        assert "ERROR" not in result.stderr and "error:" not in result.stderr.lower()
        assert rrd.stat().st_size > 10_000
