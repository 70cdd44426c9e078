from __future__ import annotations

import json
from pathlib import Path

import pytest

from kejia.cli import main
from pipeline.kb import KnowledgeBase
from pipeline.planning import Plan, check_plan
from pipeline.planning.synthetic import kb_from_blocks

PAPER = "grasp(6,0), putdown(6,1), grasp(7,2), putdown(7,3), grasp(2,4), putdown(2,5), grasp(3,6)"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["plan", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_prints_the_papers_plan_and_statistics(capsys: pytest.CaptureFixture[str],
                                                    table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target", "3")
    assert code == 0
    assert f"plan (7 steps, validated): {PAPER}" in out
    assert "porridge" in out
    assert "horizon 7 (lower bound 7)" in out and "1 solver call" in out


def test_json_output_is_the_plan_format(capsys: pytest.CaptureFixture[str],
                                        table1_kb_path: Path, table1_kb: KnowledgeBase) -> None:
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target", "3", "--goal", "give",
                        "--json")
    assert code == 0
    data = json.loads(out)
    assert data["plan"] == PAPER + ", give(3,7)"
    assert data["target_name"] == "porridge" and data["valid"] is True
    assert data["stats"]["horizon"] == 8 and data["stats"]["solver_calls"] == 1
    plan = Plan.from_json_dict(data)
    check_plan(table1_kb, plan)


def test_bfs_planner_gives_the_same_length(capsys: pytest.CaptureFixture[str],
                                           table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target", "3", "--planner",
                        "bfs", "--json")
    assert code == 0 and len(json.loads(out)["steps"]) == 7


def test_sentence_target_is_parsed_and_grounded(capsys: pytest.CaptureFixture[str],
                                                table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target",
                        "the food to the left of a drink", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["target"] == 3 and data["plan"] == PAPER
    assert data["query"]["lf"] == "lambda x. exists y. food(x) & left_rel(x, y) & drink(y)"


@pytest.mark.parametrize(("target", "words"), [
    ("I want food", "matches 2 objects: 3 (porridge), 8 (mushroom sauce)"),
    ("the can above a box", "no object matches"),
    ("12", "target 12 is not an object"),
])
def test_bad_targets_are_one_line_errors(capsys: pytest.CaptureFixture[str],
                                         table1_kb_path: Path, target: str, words: str) -> None:
    code, out, err = _run(capsys, "--kb", str(table1_kb_path), "--target", target)
    assert code == 1 and out == ""
    assert words in err and err.count("\n") == 1 and "Traceback" not in err


def test_no_plan_reasons_are_one_line_errors(capsys: pytest.CaptureFixture[str],
                                             table1_kb_path: Path, tmp_path: Path) -> None:
    code, _, err = _run(capsys, "--kb", str(table1_kb_path), "--target", "3",
                        "--max-horizon", "5")
    assert code == 1 and "at least 7 steps" in err
    cyclic = tmp_path / "cycle.json"
    cyclic.write_text(kb_from_blocks([1, 2, 3], in_front=[(2, 1), (3, 2)],
                                     on_top=[(2, 3)]).dumps())
    code, _, err = _run(capsys, "--kb", str(cyclic), "--target", "1")
    assert code == 1 and "cycle" in err
    code, _, err = _run(capsys, "--kb", str(tmp_path / "missing.json"), "--target", "1")
    assert code == 1 and "missing.json" in err


def test_without_pruning_and_bound_the_solver_proves_each_horizon(
        capsys: pytest.CaptureFixture[str], table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target", "3", "--no-prune",
                        "--no-bound", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["plan"] == PAPER
    stats = data["stats"]
    assert (stats["lower_bound"], stats["solver_calls"], stats["relevant"]) == (0, 8, 8)
