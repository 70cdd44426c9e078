from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning import Goal
from replay.reader import open_recording
from replay.walkthrough import walk
from tests.conftest import RECORDINGS, REPO

SAMPLE = RECORDINGS / "table1.mcap"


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


def test_sample_regenerates_byte_identically(tmp_path: Path) -> None:
    kejia = Path(sys.executable).parent / "kejia"  # the console script of this environment
    subprocess.run(["bash", str(RECORDINGS / "regenerate.sh"), str(tmp_path)], check=True,
                   env={**os.environ, "KEJIA": str(kejia)})
    assert (tmp_path / "table1.mcap").read_bytes() == SAMPLE.read_bytes()
