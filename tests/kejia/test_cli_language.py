"""``kejia parse``, ``kejia ground``, ``kejia annotate train``: outputs, golden JSON, errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from kejia.cli import main
from pipeline.kb import KnowledgeBase
from tests.conftest import REPO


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
    assert code == 3  # "shiny" is a content word the reading left out: incomplete
    data = json.loads(out)
    assert data["complete"] is False and data["skipped_content"] == ["shiny"]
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
    # issue 15: `>=` passed with no learning at all. The held-out sentences say "beverage",
    # which the seed does not know: the base parser misses those, the trained one does not
    base, after = report["test_exact_match_base"], report["test_exact_match"]
    assert after["accuracy"] > base["accuracy"]
    assert after["correct"] > base["correct"]
    assert err == ""  # no progress bar in a pipe
    assert report["epochs"][0]["epoch"] == 1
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


# ------------------------------------------------------------------ golden --json, errors
# Each run is a fresh interpreter with a different PYTHONHASHSEED: string hashing (set and
# dict orders) differs between the two runs, as it does between a user's two runs.
TABLE3 = ("Tell me what objects are on the table?\nI want food\nThe food is below a box\n"
          "I want the drínk\n我要牛奶\n")


# One interpreter runs every command in turn (in process, stdin and stdout replaced) and
# prints each command's exit status and output as JSON.
_SESSION = """
import contextlib, io, json, sys
from kejia.cli import main
results = []
for argv, stdin in json.loads(sys.argv[1]):
    sys.stdin = io.StringIO(stdin)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(argv)
    results.append([code, out.getvalue()])
sys.__stdout__.write(json.dumps(results))
"""


def _session(commands: list[tuple[list[str], str]], hash_seed: str) -> list[tuple[int, str]]:
    env = {**os.environ, "PYTHONHASHSEED": hash_seed}
    done = subprocess.run([sys.executable, "-c", _SESSION, json.dumps(commands)], text=True,
                          capture_output=True, cwd=REPO, env=env, timeout=600, check=False)
    assert done.returncode == 0, done.stderr
    return [(code, out) for code, out in json.loads(done.stdout)]


@pytest.mark.slow
def test_every_json_output_is_byte_identical_across_runs(table1_kb_path: Path,
                                                         tmp_path: Path) -> None:
    kb = str(table1_kb_path)
    data, model = str(tmp_path / "weg.jsonl"), str(tmp_path / "model.json")
    commands = [
        (["parse", "--json", "-"], "the drink to the right of a food\n"
         "I want the drink which is to the left of a food\nwhat is on the box\n"),
        (["parse", "--json", "--k", "5", "the drink behind the can which is right of a box"], ""),
        (["ground", "--json", "--kb", kb, "I want food"], ""),
        (["ground", "--json", "--kb", kb, "--lf", "lambda x. exists y. exists z. drink(x) & "
          "left_rel(x, y) & food(y) & behind_rel(x, z) & object(z)"], ""),
        (["chat", "--json", "--kb", kb, "--list-up-to", "3"], TABLE3),
        (["annotate", "generate", "--scenes", "1", "--seed", "4", "--objects", "4:5",
          "--per-object", "1", "--paraphrases", "1", "--kb", kb, "-o", data], ""),
        (["annotate", "train", data, "-o", model, "--epochs", "1", "--json"], ""),
    ]
    runs = []
    for hash_seed in ("1", "2"):
        results = _session(commands, hash_seed)
        assert [code for code, _ in results] == [0] * len(commands), results
        runs.append((results, Path(data).read_bytes(), Path(model).read_bytes()))
    first, second = runs
    for (argv, _), a, b in zip(commands, first[0], second[0], strict=True):
        assert a == b, f"kejia {' '.join(argv)} differs between runs"
    assert first[1:] == second[1:]  # the dataset and the model files too
    rows = [json.loads(line) for line in first[0][0][1].splitlines()]
    assert [len(r["parses"]) > 0 for r in rows] == [True, True, True]
    assert json.loads(first[0][6][1])["train_examples"] > 0


@pytest.mark.parametrize("argv, needle", [
    (["parse", "--model", "{missing}", "the drink"], "cannot read parser model {missing}"),
    (["parse", "--model", "{bad}", "the drink"], "parser model {bad} is not valid JSON"),
    (["parse", "--model", "{missing_ccg}", "the drink"], "cannot read lexicon {missing_ccg}"),
    (["parse", "--k", "0", "the drink"], "--k must be at least 1"),
    (["ground", "--kb", "{missing}", "the drink"], "{missing}"),
    (["chat", "--kb", "{table}", "--model", "{bad}"], "{bad}"),
    (["annotate", "train", "{missing_data}", "-o", "{out}"], "{missing_data}: cannot read"),
    (["annotate", "generate", "-o", "{tmp}/x.csv", "--scenes", "0"], "x.csv"),
])
def test_errors_are_one_prefixed_line_naming_the_file(capsys, tmp_path: Path,
                                                      table1_kb_path: Path, argv: list[str],
                                                      needle: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{", encoding="utf-8")
    names = {"missing": str(tmp_path / "missing.json"), "bad": str(bad),
             "missing_ccg": str(tmp_path / "missing.ccg"), "table": str(table1_kb_path),
             "missing_data": str(tmp_path / "missing.jsonl"), "out": str(tmp_path / "m.json"),
             "tmp": str(tmp_path)}
    code, _, err = _run(capsys, *[a.format(**names) for a in argv])
    assert code == 1
    command = " ".join(argv[:2]) if argv[0] == "annotate" else argv[0]
    assert err.startswith(f"kejia {command}: error: "), err
    assert len(err.splitlines()) == 1, err
    assert needle.format(**names) in err
    assert "Errno" not in err and "Traceback" not in err


def test_ground_lf_with_a_free_variable_is_an_error(capsys, table1_kb_path: Path) -> None:
    """Issue 7.9: ``--lf`` with a free variable grounded to the empty set."""
    code, out, err = _run(capsys, "ground", "--kb", str(table1_kb_path), "--lf",
                          "lambda x. left_rel(x, y)", "--json")
    assert code == 1 and out == ""
    assert err.startswith("kejia ground: error: ") and "free variable y" in err
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path), "--lf",
                        'lambda x. left_rel(x, "ice tea")', "--json")
    assert code == 0 and json.loads(out)["ids"] == [1]


def test_a_failed_training_keeps_the_existing_model(capsys, tmp_path: Path) -> None:
    model = tmp_path / "m.json"
    model.write_text("precious", encoding="utf-8")
    data = tmp_path / "empty.jsonl"
    data.write_text("\n", encoding="utf-8")
    code, _, err = _run(capsys, "annotate", "train", str(data), "-o", str(model))
    assert code == 1 and "holds no examples" in err
    assert model.read_text(encoding="utf-8") == "precious"


@pytest.mark.parametrize("text, tokens, code", [
    ("I want the drínk", ["i", "want", "the", "drínk"], 1),  # one unknown word, not "dr nk"
    ("我要牛奶", ["我要牛奶"], 1),
    ("хочу молоко", ["хочу", "молоко"], 1),
    ("ｔｈｅ ｄｒｉｎｋ", ["the", "drink"], 0),
    ("the Müller-Käse left of the café", ["the", "müller", "käse", "left", "of", "the",
                                          "café"], 1),
])
def test_parse_of_accented_and_non_latin_text(capsys, text: str, tokens: list[str],
                                              code: int) -> None:
    status, out, _ = _run(capsys, "parse", "--json", text)
    assert (status, json.loads(out)["tokens"]) == (code, tokens)


def test_chat_names_non_latin_objects(monkeypatch, capsys, tmp_path: Path) -> None:
    import io

    kb = {"format": "kejia.kb/1", "objects": [
        {"id": 1, "name": "牛奶", "categories": ["drink"]},
        {"id": 2, "name": "café", "categories": ["drink"]}]}
    path = tmp_path / "kb.json"
    path.write_text(json.dumps(kb, ensure_ascii=False), encoding="utf-8")
    monkeypatch.setattr("sys.stdin", io.StringIO("I want the 牛奶\nI want the Café\n"))
    assert main(["chat", "--kb", str(path), "--json"]) == 0
    turns = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [t["candidates"] for t in turns] == [[1], [2]]


def test_train_shows_a_progress_bar_on_a_terminal(monkeypatch, tmp_path: Path) -> None:
    import io

    from annotate.dataset import Example, write_dataset

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    data = tmp_path / "d.jsonl"
    write_dataset(data, [
        Example.create(id="a", scene_id="s", sentence="the beverage", lf="lambda x. drink(x)",
                       grounding=[]),
        Example.create(id="b", scene_id="s", sentence="I want food", lf="lambda x. food(x)",
                       grounding=[])])
    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main(["annotate", "train", str(data), "-o", str(tmp_path / "m.json"),
                 "--epochs", "2"]) == 0
    assert "training [" in terminal.getvalue()


def test_incomplete_readings_exit_3_and_name_the_words(capsys, table1_kb_path: Path) -> None:
    code, out, err = _run(capsys, "ground", "--kb", str(table1_kb_path), "--json",
                          "the drink which is no bottle")
    data = json.loads(out)
    assert code == 3 and data["complete"] is False and data["skipped_content"] == ["no"]
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path),
                        "the beverage behind a can")
    assert code == 3 and "incomplete: the reading skipped the content word 'beverage'" in out
    code, out, err = _run(capsys, "parse", "--no-derivation", "the tallest drink")
    assert code == 3 and "skipped content words: tallest" in out and "'tallest'" in err
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path), "--json",
                        "the drink to the right of a food")
    assert code == 0 and json.loads(out)["complete"] is True and json.loads(out)["ids"] == [4]


def test_ground_says_what_the_kb_cannot_decide(capsys, table1_kb_path: Path) -> None:
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path), "--json",
                        "the leftmost drink")
    data = json.loads(out)
    assert code == 0 and data["ids"] == [1, 6] and data["decided"] is False
    assert data["certain"] == [] and "leftmost" in data["notes"][0]
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path),
                        "the bottle between the pretz and the barbecue chip")
    assert code == 0 and "grounding: {6 water}" in out and "undecided" not in out
    code, out, _ = _run(capsys, "ground", "--kb", str(table1_kb_path), "the can next to the water")
    assert "undecided: the knowledge base has no positions" in out


def test_too_long_sentence_is_an_error_not_a_cut(capsys) -> None:
    code, _, err = _run(capsys, "parse", *(["the drink to the left of a food"] * 4))
    assert code == 1 and "at most 24 (ParserConfig.max_tokens" in err
    assert err.startswith("kejia parse: error:")
