"""rerun 0.41's ``rerun mcap check`` and ``rerun mcap convert`` accept a full recording."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from recorder import topics as T
from recorder.logformat import CodecOptions
from recorder.topics import DIALOGUE_LOG, SIM_INSTANCE_MASK, TOPICS, ImageCodec
from recorder.writer import FixedLatency, Recorder, RecorderOptions

from . import synthetic as S

RERUN = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory, table1_kb: Any) -> list[Path]:
    out = []
    for codecs in (CodecOptions(), CodecOptions(rgb=ImageCodec.JPEG, depth=ImageCodec.PNG)):
        path = tmp_path_factory.mktemp("rerun") / f"{codecs.rgb}-{codecs.depth}.mcap"
        opts = RecorderOptions(clock=FixedLatency(), codecs=codecs,
                               mirrors=frozenset({DIALOGUE_LOG, SIM_INSTANCE_MASK}))
        with Recorder(path, options=opts) as rec:
            for topic, sample in S.SyntheticSource(kinect_hz=5).samples(2.1):
                rec.write(topic, sample)
            for topic, message in _replay_messages(table1_kb):
                rec.write(topic, message, capture_ns=S.START_NS + 2_000_000_000)
        out.append(path)
    return out


def _replay_messages(kb: Any) -> list[tuple[str, Any]]:
    from recorder.proto.kejia import grounding_pb2, parse_pb2, plan_pb2
    from replay.kbmsg import kb_to_message

    plan = plan_pb2.Plan(target=3)
    plan.steps.add(action="grasp", object=6, step=0)
    return [(T.KB, kb_to_message(kb, S.START_NS)),
            (T.PARSE, parse_pb2.Parse(utterance="I want food", logical_form="(food $0)")),
            (T.GROUNDING, grounding_pb2.Grounding(object_ids=[3, 8], status="ambiguous")),
            (T.PLAN, plan)]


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
        assert seen == set(TOPICS), result.stdout
        assert all(row[0] == "ok" for row in rows), result.stdout


@pytest.mark.skipif(RERUN is None, reason="the rerun binary is not installed")
def test_rerun_mcap_convert_writes_an_rrd(recordings: list[Path], tmp_path: Path) -> None:
    for path in recordings:
        rrd = tmp_path / (path.stem + ".rrd")
        result = _rerun("mcap", "convert", str(path), "-o", str(rrd))
        assert result.returncode == 0, result.stderr
        assert "ERROR" not in result.stderr and "error:" not in result.stderr.lower()
        assert rrd.stat().st_size > 10_000
