"""``kejia annotate extract | merge | agreement | serve | train`` on annotation datasets."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from annotate.dataset import Example, read_dataset
from annotate.dataset_v2 import Status
from annotate.descriptions import AnnotationDataset
from annotate.errors import AnnotateError
from annotate.extract import ExtractError
from annotate.extract_table import Scene, SceneImage, write_scenes
from annotate.merge import MergeError
from kejia.commands import (
    annotate_agreement,
    annotate_extract,
    annotate_merge,
    annotate_serve,
    annotate_train,
)
from pipeline.kb import KnowledgeBase
from tests.conftest import RECORDINGS


def _run(module: object, *argv: str) -> int:
    parser = argparse.ArgumentParser()
    module.add_arguments(parser)  # type: ignore[attr-defined]
    return module.run(parser.parse_args(list(argv)))  # type: ignore[attr-defined]


@pytest.fixture
def ds(tmp_path: Path, table1_kb: KnowledgeBase) -> Path:
    """A two-scene dataset of the paper's Table 1 (no images needed for these commands),
    annotated by al and bo on the same sentences."""
    folder = tmp_path / "ds"
    scenes = [Scene(id=f"t-{i}", recording="x.mcap", log_ns=i, stamp_ns=i,
                    kb_source="ground-truth", kb=table1_kb, ground_truth=table1_kb,
                    images=(SceneImage("kinect", f"images/t-{i}_kinect.jpg", 640, 480),))
              for i in range(2)]
    write_scenes(folder, scenes)
    data = AnnotationDataset(folder)
    for who, ids in (("al", (1, 6)), ("bo", (1,))):
        for scene in ("t-0", "t-1"):
            data.save(Example(id="", scene_id=scene, sentence="the drink left of a food",
                              lf="lambda x. exists y. drink(x) & left_rel(x, y) & food(y)",
                              grounding=ids, annotator=f"human:{who}",
                              status=Status.CONFIRMED, time="2026-12-16T09:00:00Z"))
    data.save(Example(id="", scene_id="t-0", sentence="mumble", lf="", grounding=(),
                      annotator="human:al", status=Status.REJECTED,
                      time="2026-12-16T09:01:00Z"))
    return folder


def test_merge_agreement_and_train(ds: Path, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "all.parquet"
    assert _run(annotate_merge, str(ds), "-o", str(out)) == 0
    merged = read_dataset(out)
    assert len(merged) == 5 and all(e.kb is not None for e in merged)
    assert "wrote 5 descriptions from 1 source" in capsys.readouterr().err
    assert _run(annotate_merge, str(ds), str(out), "-o", str(tmp_path / "g.jsonl"),
                "--confirmed-only") == 0
    assert len(read_dataset(tmp_path / "g.jsonl")) == 4  # the duplicates dropped
    assert "(dropped: duplicate 4, not confirmed 2)" in capsys.readouterr().err
    assert _run(annotate_agreement, str(ds), "--json") == 0
    (pair,) = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert (pair["a"], pair["b"], pair["scenes"], pair["items"]) == (
        "human:al", "human:bo", 2, 2)
    assert pair["lf_exact"] == 1.0 and 0 < pair["kappa"] < 1
    assert _run(annotate_train, str(ds), str(tmp_path / "g.jsonl"), "-o",
                str(tmp_path / "m.json"), "--epochs", "1", "--json") == 0
    report = json.loads(capsys.readouterr().out)
    assert report["train_examples"] == 8  # confirmed ones of both sources, not the rejected
    assert (tmp_path / "m.json").exists()
    with pytest.raises(AnnotateError, match="every example is held out"):
        _run(annotate_train, str(ds), "-o", str(tmp_path / "m2.json"), "--test-scenes", "1")


def test_errors_are_one_line_before_any_work(ds: Path, tmp_path: Path) -> None:
    with pytest.raises(ExtractError, match="not empty"):
        _run(annotate_extract, str(RECORDINGS / "table1.mcap"), "-o", str(ds))
    with pytest.raises(ExtractError, match="duration"):
        _run(annotate_extract, str(RECORDINGS / "table1.mcap"), "-o", str(tmp_path / "n"),
             "--every", "soon")
    with pytest.raises(AnnotateError, match="unknown dataset file type"):
        _run(annotate_merge, str(ds), "-o", str(tmp_path / "x.csv"))
    other = tmp_path / "other.jsonl"
    changed = [e for e in read_dataset(_export(ds, tmp_path))]
    from dataclasses import replace

    from annotate.dataset import write_dataset

    write_dataset(other, [replace(changed[0], grounding=(4,))])
    with pytest.raises(MergeError, match="differs between"):
        _run(annotate_merge, str(ds), str(other), "-o", str(tmp_path / "m.jsonl"))
    single = tmp_path / "single.jsonl"
    write_dataset(single, changed[:1])
    with pytest.raises(AnnotateError, match="needs two annotators"):
        _run(annotate_agreement, str(single))
    with pytest.raises(AnnotateError, match="port"):
        _run(annotate_serve, str(ds), "--port", "70000")
    with pytest.raises(AnnotateError, match="scene table"):
        _run(annotate_serve, str(tmp_path), "--port", "0")


def _export(ds: Path, tmp_path: Path) -> Path:
    out = tmp_path / "export.jsonl"
    _run(annotate_merge, str(ds), "-o", str(out))
    return out


@pytest.mark.slow  # a child process that imports the tool: about 2 s idle
def test_serve_serves_until_stopped(ds: Path) -> None:
    import os
    import signal
    import subprocess
    import sys
    import urllib.request

    kejia = Path(sys.executable).with_name("kejia")
    proc = subprocess.Popen([str(kejia), "annotate", "serve", str(ds), "--port", "0"],
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # "annotating DS at http://127.0.0.1:PORT/ ..."
        url = line.split(" at ", 1)[1].split()[0]
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url + "api/annotators/al", timeout=30) as resp:
            assert json.loads(resp.read())["descriptions"] == 3
    finally:
        os.kill(proc.pid, signal.SIGINT)  # Ctrl-C
        assert proc.wait(30) == 0
