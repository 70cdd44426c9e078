"""``kejia annotate generate`` (the module the ``annotate`` group mounts as ``generate``)."""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import pytest

from annotate.dataset import read_dataset
from annotate.errors import AnnotateError
from annotate.kb_lookup import KBResolver
from kejia.commands import annotate_generate


def _run(*argv: str) -> int:
    parser = argparse.ArgumentParser()
    annotate_generate.add_arguments(parser)
    return annotate_generate.run(parser.parse_args(list(argv)))


def test_generate_is_deterministic_and_valid(tmp_path: Path, table1_kb_path: Path) -> None:
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    for out in (a, b):
        assert _run("-o", str(out), "--scenes", "2", "--seed", "3",
                    "--kb", str(table1_kb_path)) == 0
    assert a.read_bytes() == b.read_bytes()
    examples = read_dataset(a)
    assert {e.scene_id for e in examples} == {"table1_kb", "sim-3-0000", "sim-3-0001"}
    assert {e.split for e in examples} == {"train", "test"}
    _run("-o", str(tmp_path / "c.jsonl"), "--scenes", "2", "--seed", "4")
    assert (tmp_path / "c.jsonl").read_bytes() != a.read_bytes()


def test_generate_parquet_with_kb_files(tmp_path: Path) -> None:
    out = tmp_path / "d.parquet"
    assert _run("-o", str(out), "--scenes", "2", "--kb-dir", str(tmp_path / "kbs"),
                "--no-split", "--per-object", "1", "--paraphrases", "1") == 0
    examples = read_dataset(out)
    assert examples and all(e.kb is None and e.kb_ref for e in examples)
    assert all(e.split is None for e in examples)
    resolve = KBResolver.for_dataset(out)
    for e in examples:
        kb = resolve(e)
        assert set(e.grounding) <= set(kb.ids)


def test_generate_holdout_option(tmp_path: Path) -> None:
    out = tmp_path / "h.jsonl"
    _run("-o", str(out), "--scenes", "1", "--holdout", "family=inform")
    examples = read_dataset(out)
    assert all((e.split == "test") == (e.family == "inform") for e in examples)


def test_generate_rejects_duplicate_scene_ids(tmp_path: Path, table1_kb_path: Path) -> None:
    with pytest.raises(AnnotateError, match="share the id"):
        _run("-o", str(tmp_path / "x.jsonl"), "--scenes", "0", "--kb", str(table1_kb_path),
             "--kb", str(table1_kb_path))


def test_through_the_kejia_command(tmp_path: Path, capsys) -> None:
    from kejia.cli import main

    out = tmp_path / "d.jsonl"
    assert main(["annotate", "generate", "--scenes", "1", "--seed", "2", "-o", str(out)]) == 0
    assert "examples from 1 scene to" in capsys.readouterr().err
    assert read_dataset(out)
    assert main(["annotate", "generate", "--scenes", "1", "-o", str(tmp_path / "x.csv")]) == 1
    assert "unknown dataset file type" in capsys.readouterr().err


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_only(tmp_path: Path, monkeypatch, table1_kb_path: Path,
                                         capsys) -> None:
    from kejia.cli import main

    argv = ["annotate", "generate", "--scenes", "0", "--kb", str(table1_kb_path),
            "--per-object", "1", "--paraphrases", "1", "-o", str(tmp_path / "d.jsonl")]
    assert main(argv) == 0
    assert "generating [" not in capsys.readouterr().err  # a pipe: no bar
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main(argv) == 0
    assert "generating [" in terminal.getvalue() and "1/1" in terminal.getvalue()


def test_generate_constructs_beyond_the_paper(tmp_path: Path, table1_kb_path: Path) -> None:
    # issue 13 B: the generator covers the new constructs from the command line too
    plain, more = tmp_path / "p.jsonl", tmp_path / "c.jsonl"
    _run("-o", str(plain), "--scenes", "1", "--seed", "5")
    _run("-o", str(more), "--scenes", "1", "--seed", "5",
         "--constructs", "negation,between", "--per-construct", "3")
    families = [e.family for e in read_dataset(more)]
    assert families.count("negation") == 3 and families.count("between") == 3
    # without the option, the paper's fragment only, as before
    base = [e.family for e in read_dataset(plain)]
    assert not {"negation", "between"} & set(base)
    assert [f for f in families if f not in ("negation", "between")] == base
    with pytest.raises(AnnotateError, match="unknown construct 'bogus'"):
        _run("-o", str(tmp_path / "x.jsonl"), "--scenes", "0", "--kb", str(table1_kb_path),
             "--constructs", "bogus")
