"""``kejia plan --placement``: plans that say where every removed object goes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kejia.cli import main
from tests.pipeline.planning import tables

TABLE = ["--table", "0.5", "1.1", "-0.5", "0.5"]


@pytest.fixture(scope="module")
def geo_kb(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("kb") / "table1_geometry.json"
    path.write_text(tables.table1().kb.dumps())
    return path


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["plan", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_placement_plan_names_cells_and_poses(capsys: pytest.CaptureFixture[str],
                                              geo_kb: Path) -> None:
    code, out, _ = _run(capsys, "--kb", str(geo_kb), "--target", "3",
                        "--placement", *TABLE)
    assert code == 0
    assert "plan (7 actions, arm travel" in out and "validated" in out
    assert out.count("cell(") >= 6 and "optimal" in out


def test_placement_json_is_deterministic(capsys: pytest.CaptureFixture[str],
                                         geo_kb: Path) -> None:
    argv = ("--kb", str(geo_kb), "--target", "3", "--goal", "give", "--placement", *TABLE,
            "--json")
    _, first, _ = _run(capsys, *argv)
    _, again, _ = _run(capsys, *argv)
    assert first == again
    data = json.loads(first)
    assert data["format"] == "kejia.placed_plan/1" and data["valid"] is True
    assert data["cost"]["actions"] == 8 and data["target_names"] == ["porridge"]
    puts = [s for s in data["steps"] if s["action"] == "putdown"]
    assert {s["object"] for s in puts} == {2, 6, 7}
    assert all(s["location"].startswith("cell(") and len(s["pose"]) == 3 for s in puts)


@pytest.mark.parametrize(("argv", "words"), [
    (["--placement"], "needs the table's extent"),
    (["--placement", *TABLE, "--planner", "bfs"], "has no placement mode"),
    (["--placement", *TABLE, "--target", "1"], "goal 'hold' takes one target"),
    (["--placement", *TABLE, "--robot", "-1", "0"], "outside its reach"),
    (["--target", "1"], "need --placement"),
])
def test_errors_are_one_line(capsys: pytest.CaptureFixture[str], geo_kb: Path,
                             argv: list[str], words: str) -> None:
    code, out, err = _run(capsys, "--kb", str(geo_kb), "--target", "3", *argv)
    assert code == 1 and out == ""
    assert err.startswith("kejia plan: error:") and words in err and err.count("\n") == 1


def test_paper_kb_without_geometry_is_refused(capsys: pytest.CaptureFixture[str],
                                              table1_kb_path: Path) -> None:
    code, _, err = _run(capsys, "--kb", str(table1_kb_path), "--target", "3", "--placement",
                        *TABLE)
    assert code == 1 and "needs every object's position and size" in err
