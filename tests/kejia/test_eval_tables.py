"""``kejia eval tables``: the same bytes on a rerun; docs/evaluation.md shows what it wrote."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from annotate.tables_render import FILES
from kejia.cli import build_parser, main
from kejia.commands.eval_tables import tables_config

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "evaluation.md"
TINY = ["--instances-per-object", "2", "--recognition-objects", "pretz",
        "--relation-scenes", "0", "--grounding-scenes", "1", "--grounding-objects", "2:2",
        "--epochs", "0", "--no-genlex", "--users", "1", "--dialogues", "1",
        "--kb-source", "ground-truth"]


@pytest.mark.slow
def test_tables_are_the_same_bytes_on_a_rerun(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    for name in ("a", "b"):
        assert main(["eval", "tables", "--out", str(tmp_path / name), *TINY]) == 0
    out = capsys.readouterr().out
    assert "| RCO (simulated, LOOCV) |" in out and "| paper: User 1 | 10 | 8 | 23/26 |" in out
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(FILES)
    for name in FILES:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), \
            name
    dialogues = (tmp_path / "a" / "architecture.jsonl").read_text().splitlines()
    assert len(dialogues) == 1 and json.loads(dialogues[0])["user"] == "User 1"


def _documented_command() -> list[str]:
    text = DOC.read_text()
    found = re.findall(r"^kejia eval tables --out docs/evaluation[^\n]*$", text, re.M)
    assert len(found) == 1, "docs/evaluation.md names one command for its figures"
    return shlex.split(found[0])[1:]


def test_the_doc_embeds_exactly_what_its_command_wrote() -> None:
    text = DOC.read_text()
    folder = ROOT / "docs" / "evaluation"
    assert sorted(p.name for p in folder.iterdir()) == sorted(FILES)
    blocks = dict(re.findall(r"<!-- begin (docs/evaluation/\S+) -->\n(.*?)<!-- end \1 -->",
                             text, re.S))
    assert sorted(blocks) == ["docs/evaluation/table4.md", "docs/evaluation/table5.md"]
    for path, block in blocks.items():
        assert block == (ROOT / path).read_text(), f"{path} differs from its copy in the doc"
    images = re.findall(r"!\[[^\]]*\]\((evaluation/[^)]+)\)", text)
    assert sorted(images) == ["evaluation/table4.png", "evaluation/table5.png"]
    # the files come from the documented command: its configuration is the one written
    args = build_parser().parse_args(_documented_command())
    written = json.loads((folder / "config.json").read_text())
    assert written == json.loads(json.dumps(tables_config(args).to_json_dict()))


def test_eval_architecture_prints_each_user_and_dialogue(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "architecture", "--users", "1", "--dialogues", "1",
                 "--kb-source", "ground-truth", "--transcripts"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("user     groups correct   queries  style\nUser 1 ")
    assert "  dialogue 1 in arch-0-u1-d01 " in out and "    U: " in out and "    R: " in out
    assert "(paper: 25/30 = 0.83)" in out


def test_eval_architecture_refuses_a_fourth_user(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval", "architecture", "--users", "4"])
    assert exc.value.code == 2
    assert "need 1 to 3 users, got 4" in capsys.readouterr().err
