"""Readable differences from a golden summary: turn, KB row, plan step, configuration."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from replay.golden import GoldenError, compare_summaries, load_golden
from tests.conftest import RECORDINGS

GOLDEN = RECORDINGS / "table1.golden.json"


@pytest.fixture(scope="module")
def golden() -> dict:
    return load_golden(GOLDEN)


def test_equal_summaries_have_no_difference(golden: dict) -> None:
    assert compare_summaries(golden, copy.deepcopy(golden)) == []


def test_differences_name_the_turn_the_kb_row_and_the_plan_step(golden: dict) -> None:
    got = copy.deepcopy(golden)
    got["turns"][1]["reply"] = "Which food?"
    porridge = next(o for o in got["kbs"][0]["kb"]["objects"] if o["id"] == 3)
    porridge["relations"]["below"] = []
    got["plans"][0]["steps"][4] = "grasp(7,4)"
    got["config"]["planner_config"]["prune"] = False
    lines = compare_summaries(golden, got)
    assert "config: planner_config.prune: true -> false" in lines
    assert any(line.startswith("turn 2 ('I want food' at 1.800 s): reply:") for line in lines)
    assert any("object 3 (porridge): below: [2] -> []" in line for line in lines)
    assert any("step 4: grasp(2,4) -> grasp(7,4)" in line for line in lines)


def test_a_missing_or_foreign_golden_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(GoldenError, match="--update-golden"):
        load_golden(tmp_path / "absent.golden.json")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "kejia.kb/1"}))
    with pytest.raises(GoldenError, match="not a replay summary"):
        load_golden(other)


def test_kb_differences_name_object_and_relation(table1_kb) -> None:  # type: ignore[no-untyped-def]
    from pipeline.kb import KBObject, KnowledgeBase, Relation
    from replay.golden import kb_differences

    assert kb_differences(table1_kb, table1_kb) == []
    objects = [o if o.id != 8 else KBObject(8, "unknown", ()) for o in table1_kb.objects]
    relations = {r: [p for p in table1_kb.pairs(r) if 2 not in p] for r in Relation}
    changed = KnowledgeBase.create(objects, relations)
    lines = kb_differences(table1_kb, changed)
    assert "object 3 (porridge): below: [2] -> []" in lines
    assert 'object 8 (mushroom sauce): name: "mushroom sauce" -> "unknown"' in lines
