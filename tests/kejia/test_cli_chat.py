"""``kejia chat``: one reply line per input line, JSON Lines with --json, clean errors."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from kejia.cli import main

TABLE3 = ("Tell me what objects are on the table?\n"
          "I want food\n"
          "The food is below a box\n")


def _chat(monkeypatch, capsys, stdin: str, *args: str) -> tuple[int, str, str]:
    monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
    code = main(["chat", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_table3_text(monkeypatch, capsys, table1_kb_path: Path) -> None:
    code, out, _ = _chat(monkeypatch, capsys, TABLE3, "--kb", str(table1_kb_path))
    assert code == 0
    assert out.splitlines() == [
        "There are eight objects on the table. Which one do you want?",
        "Ok, there are two kinds of food on the table. Which one do you want?",
        "Ok, you want the porridge. I will fetch it for you.",
    ]


def test_table3_json_lines(monkeypatch, capsys, table1_kb_path: Path) -> None:
    code, out, _ = _chat(monkeypatch, capsys, "\n# a comment\n" + TABLE3, "--kb",
                         str(table1_kb_path), "--json")
    assert code == 0
    turns = [json.loads(line) for line in out.splitlines()]
    assert [t["turn"] for t in turns] == [1, 2, 3]
    assert [t["act"] for t in turns] == ["ask", "ask", "confirm"]
    assert [t["user_act"] for t in turns] == ["query", "request", "inform"]
    assert turns[1]["candidates"] == [3, 8]
    assert turns[1]["candidate_names"] == ["porridge", "mushroom sauce"]
    assert turns[2]["goal"] == {"object_id": 3, "name": "porridge"}
    assert turns[0]["goal"] is None
    assert turns[2]["lf"] == "lambda x. exists y. food(x) & below_rel(x, y) & box(y)"
    assert set(turns[0]) == {"turn", "user", "reply", "act", "user_act", "lf", "candidates",
                             "candidate_names", "goal", "goals", "not_understood"}
    assert [t["goals"] for t in turns] == [[], [], [3]]


def test_questions_and_plural_requests_in_json(monkeypatch, capsys,
                                               table1_kb_path: Path) -> None:
    _, out, _ = _chat(monkeypatch, capsys, "how many drinks are behind the can?\n"
                      "bring me all the drinks behind the can\n", "--kb",
                      str(table1_kb_path), "--json")
    count, fetch = [json.loads(line) for line in out.splitlines()]
    assert count["user_act"] == "count" and count["act"] == "answer"
    assert count["reply"] == "There are two drinks behind a can on the table."
    assert fetch["act"] == "confirm" and fetch["goals"] == [2, 4]


def test_unknown_words_in_json(monkeypatch, capsys, table1_kb_path: Path) -> None:
    _, out, _ = _chat(monkeypatch, capsys, "I want the frobnicated food\n", "--kb",
                      str(table1_kb_path), "--json")
    (turn,) = [json.loads(line) for line in out.splitlines()]
    assert turn["not_understood"] == ["frobnicated"]
    # a content word no entry knows is asked about, never skipped (issue 13)
    assert turn["act"] == "clarify" and turn["candidates"] == [] and turn["goal"] is None
    assert turn["reply"] == "I don't know 'frobnicated'. Is it a drink, a food or a snack?"


def test_verbose_goes_to_stderr(monkeypatch, capsys, table1_kb_path: Path) -> None:
    _, out, err = _chat(monkeypatch, capsys, "I want food\n", "--kb", str(table1_kb_path), "-v")
    assert len(out.splitlines()) == 1
    assert "lambda x. food(x)" in err and "3 porridge" in err


def test_model_option(monkeypatch, capsys, tmp_path: Path, table1_kb_path: Path) -> None:
    from pipeline.language import SemanticParser

    model = tmp_path / "model.json"
    model.write_text(SemanticParser.default().dumps(), encoding="utf-8")
    code, out, _ = _chat(monkeypatch, capsys, TABLE3, "--kb", str(table1_kb_path),
                         "--model", str(model))
    assert code == 0 and out.splitlines()[-1].startswith("Ok, you want the porridge.")


@pytest.mark.parametrize("content", [None, "{not json", '{"objects": 3}'])
def test_bad_kb_is_one_line_error(monkeypatch, capsys, tmp_path: Path, content) -> None:
    kb = tmp_path / "kb.json"
    if content is not None:
        kb.write_text(content)
    code, out, err = _chat(monkeypatch, capsys, "I want food\n", "--kb", str(kb))
    assert code == 1 and out == ""
    assert err.startswith("kejia chat: error: ") and len(err.strip().splitlines()) == 1
    assert "kb.json" in err


def test_bad_model_is_one_line_error(monkeypatch, capsys, tmp_path: Path,
                                     table1_kb_path: Path) -> None:
    model = tmp_path / "m.json"
    model.write_text("{}")
    code, _, err = _chat(monkeypatch, capsys, "", "--kb", str(table1_kb_path), "--model",
                         str(model))
    assert code == 1 and err.startswith("kejia chat: error: ")


def test_list_and_confidence_options(monkeypatch, capsys, table1_kb_path: Path) -> None:
    stdin = "I want food\t0.9\nThe food is below a box\t0.2\nThe food is below a box\t0.8\n"
    code, out, _ = _chat(monkeypatch, capsys, stdin, "--kb", str(table1_kb_path),
                         "--list-up-to", "2", "--min-confidence", "0.5")
    assert code == 0
    assert out.splitlines() == [
        "Ok, there are two kinds of food on the table: the porridge and the mushroom sauce. "
        "Which one do you want?",
        "Sorry, I did not catch that. Could you say it again?",
        "Ok, you want the porridge. I will fetch it for you.",
    ]
