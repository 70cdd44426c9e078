"""``kejia parse``, ``kejia ground`` and ``kejia annotate train``."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from kejia.cli import main
from pipeline.kb import KnowledgeBase


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_parse_text(capsys) -> None:
    code, out, _ = _run(capsys, "parse", "the drink to the right of a food", "--k", "2")
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == "1. lambda x. exists y. drink(x) & right_rel(x, y) & food(y)"
    assert "category NP, act request" in lines[1]
    assert any("'to the right of'" in line for line in lines)


def test_parse_json(capsys) -> None:
    code, out, _ = _run(capsys, "parse", "I", "want", "the", "shiny", "food", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["tokens"] == ["i", "want", "the", "shiny", "food"]
    best = data["parses"][0]
    assert best["lf"] == "lambda x. food(x)"
    assert (best["category"], best["act"], best["skipped"]) == ("S[req]", "request", ["shiny"])
    assert best["derivation"]["rule"] == ">"


def test_parse_nothing(capsys) -> None:
    code, out, err = _run(capsys, "parse", "xyzzy")
    assert code == 1 and "no parse" in err
    code, out, _ = _run(capsys, "parse", "xyzzy", "--json")
    assert code == 1 and json.loads(out)["parses"] == []


@pytest.mark.parametrize("sentence, ids", [
    ("the drink to the right of a food", [4]),
    ("the food to the left of a drink", [3]),
    ("I want the drink which is to the left of a food", [1, 6]),
])
def test_ground_paper_examples(capsys, table1_kb_path: Path, sentence: str,
                               ids: list[int]) -> None:
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path), sentence, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["ids"] == ids
    assert [g["id"] for g in data["grounding"]] == ids


def test_ground_text_names_objects(capsys, table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path),
                        "I want the drink which is to the left of a food")
    assert code == 0
    assert "grounding: {1 amsa, 6 water}" in out


def test_ground_logical_form_and_kb_names(capsys, tmp_path: Path) -> None:
    kb = {"format": "kejia.kb/1", "objects": [
        {"id": 10, "name": "red mug", "categories": ["cup"], "relations": {"left": [11]}},
        {"id": 11, "name": "teapot", "categories": ["pot"]}]}
    path = tmp_path / "kb.json"
    path.write_text(json.dumps(kb))
    code, out, _ = _run(capsys, "ground", "--kb", str(path), "the red mug left of the teapot",
                        "--json")
    assert code == 0 and json.loads(out)["ids"] == [10]
    code, out, _ = _run(capsys, "ground", "--kb", str(path), "--lf",
                        "lambda x. exists y. cup(x) & left_rel(x, y) & teapot(y)", "--json")
    assert code == 0 and json.loads(out)["grounding"] == [{"id": 10, "name": "red mug"}]


def test_ground_errors_are_one_line(capsys, tmp_path: Path, table1_kb_path: Path) -> None:
    code, _, err = _run(capsys, "ground", "--kb", str(table1_kb_path), "--lf", "lambda x. (")
    assert code == 1 and err.startswith("kejia ground: error: ") and len(err.splitlines()) == 1
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    code, _, err = _run(capsys, "ground", "--kb", str(bad), "the drink")
    assert code == 1 and str(bad) in err


def test_annotate_train(capsys, tmp_path: Path, table1_kb: KnowledgeBase) -> None:
    from annotate.dataset import write_dataset
    from annotate.generate import GeneratorConfig, generate_scene_examples

    records = generate_scene_examples(
        table1_kb, "table1", seed=2,
        config=GeneratorConfig(descriptions_per_object=2, paraphrases=2, holdout=None))
    # an unseen word in the training data: "beverage"; one family held out on the command line
    records = [replace(r, sentence=r.sentence.replace("drink", "beverage")) for r in records]
    assert any("beverage" in r.sentence and r.family != "relative-verb" for r in records)
    data = tmp_path / "weg.jsonl"
    write_dataset(data, records)
    model = tmp_path / "model.json"
    code, out, err = _run(capsys, "annotate", "train", str(data), "-o", str(model),
                          "--epochs", "2", "--test-family", "relative-verb", "--json")
    assert code == 0, err
    report = json.loads(out)
    assert report["train_examples"] + report["test_examples"] == len(records)
    assert report["test_examples"] > 0
    assert any(e.startswith("beverage := N") for e in report["induced_entries"])
    assert report["test_exact_match"]["accuracy"] >= report["test_exact_match_base"]["accuracy"]
    assert "epoch 1:" in err
    code, out, _ = _run(capsys, "parse", "--model", str(model), "the beverage", "--json")
    assert json.loads(out)["parses"][0]["lf"] == "lambda x. drink(x)"


def test_annotate_without_action_prints_help(capsys) -> None:
    code, out, _ = _run(capsys, "annotate")
    assert code == 2 and "train" in out


def test_parse_stdin_json_lines(capsys, monkeypatch) -> None:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("the drink\n\nxyzzy\nI want food\n"))
    code, out, _ = _run(capsys, "parse", "-", "--json", "--k", "1")
    rows = [json.loads(line) for line in out.splitlines()]
    assert [r["text"] for r in rows] == ["the drink", "xyzzy", "I want food"]
    assert [len(r["parses"]) for r in rows] == [1, 0, 1]
    assert code == 1  # one line did not parse
