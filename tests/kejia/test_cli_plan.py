from __future__ import annotations

import json
from pathlib import Path

import pytest

from kejia.cli import main
from pipeline.kb import KnowledgeBase
from pipeline.planning import Plan, check_plan
from tests.pipeline.planning.synthetic import kb_from_blocks, random_scene, wide_scene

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
    assert (stats["lower_bound"], stats["solver_calls"], stats["movable"]) == (0, 8, 8)


@pytest.mark.parametrize("target", ["3", "the food to the left of a drink"])
def test_json_is_byte_identical_across_runs_and_holds_no_timings(
        capsys: pytest.CaptureFixture[str], table1_kb_path: Path, target: str) -> None:
    outs = [_run(capsys, "--kb", str(table1_kb_path), "--target", target, "--json")
            for _ in range(2)]
    assert outs[0][0] == 0 and outs[0] == outs[1]
    assert "time" not in outs[0][1]
    texts = [_run(capsys, "--kb", str(table1_kb_path), "--target", target) for _ in range(2)]
    assert texts[0] == texts[1] and " ms" not in texts[0][1]


def test_timings_are_a_separate_field_on_request(capsys: pytest.CaptureFixture[str],
                                                 table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target", "3", "--json",
                        "--timings")
    assert code == 0
    data = json.loads(out)
    assert set(data["timings"]) == {"solve_s", "total_s"} and data["timings"]["total_s"] > 0
    assert not any("time" in k for k in data["stats"])
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target", "3", "--timings")
    assert code == 0 and ", total " in out and " ms" in out


@pytest.mark.parametrize(("content", "words"), [
    (None, "an MCAP recording, not a knowledge base"),
    (b"\x00\x01\x02binary\xff", "not a JSON text"),
    (b"[" * 5000, "nested far deeper than a knowledge base"),
    (b"[" * 200_000, "200000 brackets: more than a knowledge base within the limits has"),
    (b"{\"format\": \"kejia.kb/1\", \"objects\": " + b"[" * 40 + b"]" * 40 + b"}",
     "nested deeper than a knowledge base may be"),
    (b"\xff\xfe{}", "not UTF-8"),
    (b'{"format": "kejia.kb/1", "objects": [{"id": 1, "name": "a", "relations": '
     b'{"behind": "23"}}]}', "objects[0].relations.behind: must be a list of object ids"),
    (b'{"objects": []}', "missing field 'format'"),
])
def test_bad_kb_files_are_one_line_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                          content: bytes | None, words: str) -> None:
    path = tmp_path / "kb.json"
    if content is None:
        sample = Path(__file__).resolve().parents[2] / "recordings" / "table1.mcap"
        path.write_bytes(sample.read_bytes()[:4096])
    else:
        path.write_bytes(content)
    code, out, err = _run(capsys, "--kb", str(path), "--target", "1")
    assert code == 1 and out == ""
    assert err.startswith(f"kejia plan: error: {path}: ") and words in err, err
    assert err.count("\n") == 1 and "Traceback" not in err
    code, _, err = _run(capsys, "--kb", str(tmp_path), "--target", "1")
    assert code == 1 and "cannot read knowledge base" in err and "Errno" not in err


@pytest.mark.parametrize(("option", "value", "words"), [
    ("--time-limit", "inf", "finite number of seconds in (0, 86400]"),
    ("--time-limit", "nan", "finite number of seconds"),
    ("--time-limit", "0", "finite number of seconds"),
    ("--time-limit", "-5", "finite number of seconds"),
    ("--time-limit", "1e6", "finite number of seconds in (0, 86400], not 1000000.0"),
    ("--time-limit", "soon", "not a number: 'soon'"),
    ("--memory-limit", "inf", "finite number of MiB in (0, 1048576]"),
    ("--memory-limit", "0", "finite number of MiB"),
    ("--max-horizon", "-1", "from 0 to 100000"),
    ("--max-horizon", "2.5", "not a whole number of steps"),
])
def test_limits_are_validated_finite_positive_numbers(
        capsys: pytest.CaptureFixture[str], table1_kb_path: Path, option: str, value: str,
        words: str) -> None:
    with pytest.raises(SystemExit) as info:
        main(["plan", "--kb", str(table1_kb_path), "--target", "3", option, value])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}: " in err and words in err, err


def test_bfs_honours_the_time_limit_on_a_large_scene(capsys: pytest.CaptureFixture[str],
                                                      tmp_path: Path) -> None:
    # issue 7.7: --planner bfs on a 200-object KB ran for minutes and out of memory
    scene = random_scene(1, 200)
    path = tmp_path / "kb200.json"
    path.write_text(scene.kb.dumps())
    code, out, err = _run(capsys, "--kb", str(path), "--target", str(scene.target),
                          "--planner", "bfs", "--time-limit", "0.3")
    assert code == 1 and out == ""
    assert "within the time limit of 0.3 s (breadth-first search stopped at horizon" in err


def test_bfs_honours_the_memory_limit(capsys: pytest.CaptureFixture[str],
                                      tmp_path: Path) -> None:
    scene = random_scene(1, 200)
    path = tmp_path / "kb200.json"
    path.write_text(scene.kb.dumps())
    code, _, err = _run(capsys, "--kb", str(path), "--target", str(scene.target),
                        "--planner", "bfs", "--memory-limit", "2")
    assert code == 1
    assert "within the memory limit of 2 MiB: breadth-first search over 200 objects" in err


def test_asp_refuses_a_ground_program_over_the_memory_limit(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "wide.json"
    path.write_text(wide_scene(60).kb.dumps())
    code, _, err = _run(capsys, "--kb", str(path), "--target", "1", "--memory-limit", "1")
    assert code == 1
    assert "within the memory limit of 1 MiB: the ground program up to horizon 119" in err
    code, out, _ = _run(capsys, "--kb", str(path), "--target", "1", "--memory-limit", "64")
    assert code == 0 and "119 steps" in out


def test_a_sentence_target_with_a_lexicon_file(capsys: pytest.CaptureFixture[str],
                                               table1_kb_path: Path, tmp_path: Path) -> None:
    from pipeline.language import seed_lexicon

    lexicon = tmp_path / "seed.ccg"
    lexicon.write_text(seed_lexicon().dumps())
    code, out, _ = _run(capsys, "--kb", str(table1_kb_path), "--target",
                        "the food to the left of a drink", "--model", str(lexicon), "--json")
    assert code == 0 and json.loads(out)["target"] == 3
    code, _, err = _run(capsys, "--kb", str(table1_kb_path), "--target", "the food",
                        "--model", str(tmp_path / "missing.ccg"))
    assert code == 1 and "missing.ccg" in err and err.count("\n") == 1
