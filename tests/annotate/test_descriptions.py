"""Descriptions (kejia.weg/2), the annotation folder, the LF check and the parser's proposal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from annotate.dataset import (
    DatasetError,
    Example,
    dumps_jsonl,
    loads_jsonl,
    read_dataset,
    write_dataset,
)
from annotate.dataset_v2 import Status
from annotate.descriptions import (
    AnnotationDataset,
    confirmed_examples,
    load_training_data,
)
from annotate.descriptions_lf import LFCheckError, check_lf, propose
from pipeline.kb import KnowledgeBase
from pipeline.language import SemanticParser

LF = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"


def _desc(**kw: object) -> Example:
    base: dict[str, object] = dict(id="", scene_id="table1-0000",
                                   sentence="the drink left of a food", lf=LF, grounding=(1, 6),
                                   annotator="human:al", status=Status.CONFIRMED,
                                   time="2026-12-16T09:00:00Z")
    base.update(kw)
    return Example(**base)  # type: ignore[arg-type]


def test_version_2_round_trips_and_version_1_is_unchanged(tmp_path: Path,
                                                          table1_kb: KnowledgeBase) -> None:
    v2 = Example.create(id="a", scene_id="s", sentence="the drinks", lf="lambda x. drink(x)",
                        grounding=[6, 1, 2, 4], kb=table1_kb, status="confirmed",
                        time="2026-12-16T09:00:00+00:00", proposal_lf="lambda x. drink(x)",
                        proposal_grounding=[1, 2])
    rejected = Example.create(id="b", scene_id="s", sentence="asdf", lf="", grounding=[],
                              status="rejected")
    v1 = Example.create(id="c", scene_id="s", sentence="a can", lf="lambda x. can(x)",
                        grounding=[3])
    for suffix in ("jsonl", "parquet"):
        path = tmp_path / f"d.{suffix}"
        write_dataset(path, [v2, rejected, v1])
        assert read_dataset(path) == [v2, rejected, v1]
    lines = [json.loads(x) for x in dumps_jsonl([v2, v1]).splitlines()]
    assert [d["format"] for d in lines] == ["kejia.weg/2", "kejia.weg/1"]
    assert lines[0]["proposal_grounding"] == [1, 2] and "status" not in lines[1]
    # version 1 files keep version 1's columns
    write_dataset(tmp_path / "v1.parquet", [v1])
    import polars as pl

    assert "status" not in pl.read_parquet(tmp_path / "v1.parquet").columns
    assert v1.confirmed and v2.confirmed and not rejected.confirmed


@pytest.mark.parametrize(("change", "message"), [
    ({"status": "maybe"}, "field 'status' must be one of"),
    ({"time": "yesterday"}, "not an ISO 8601"),
    ({"time": "2026-12-16T09:00:00"}, "UTC offset"),
    ({"proposal_lf": "lambda x. drink(x"}, "field 'proposal_lf' is not a logical form"),
    ({"proposal_grounding": [1, 1]}, "proposal_grounding"),
    ({"format": "kejia.weg/1", "status": "confirmed"}, "are of kejia.weg/2"),
    ({"lf": "", "status": "confirmed"}, "field 'lf' must be a non-empty string"),
])
def test_bad_version_2_records(change: dict[str, object], message: str) -> None:
    record = {"format": "kejia.weg/2", "id": "e", "scene_id": "s", "sentence": "x",
              "lf": "lambda x. drink(x)", "grounding": [], **change}
    with pytest.raises(DatasetError, match=message):
        loads_jsonl(json.dumps(record), "d.jsonl")


def test_save_resume_and_confirmed_examples(table1_ds: Path) -> None:
    ds = AnnotationDataset(table1_ds)
    first = ds.save(_desc())
    assert first.id == "table1-0000.al.1"
    ds.save(_desc(sentence="blah", lf="", grounding=(), status=Status.REJECTED))
    ds.save(_desc(scene_id="table1-0001", annotator="human:bo"))
    # same id replaces
    ds.save(_desc(id=first.id, grounding=(1,), time="2026-12-16T09:05:00Z"))
    with pytest.raises(DatasetError, match="not in the example's knowledge base"):
        ds.save(_desc(grounding=(99,)))
    with pytest.raises(DatasetError, match="annotator name"):
        ds.save(_desc(annotator="human:../../x"))
    with pytest.raises(DatasetError, match="scene 'nope'"):
        ds.save(_desc(scene_id="nope"))
    again = AnnotationDataset(table1_ds)  # a restart reads what was saved
    assert again.annotators() == ["al", "bo"]
    mine = again.descriptions("al")
    assert [(e.id, e.grounding, e.status) for e in mine] == [
        ("table1-0000.al.1", (1,), Status.CONFIRMED),
        ("table1-0000.al.2", (), Status.REJECTED)]
    assert again.progress("al").next_scene == "table1-0001"
    assert again.progress("bo").next_scene == "table1-0000"
    assert (again.progress("al").done, again.progress("al").total) == (1, 3)
    gold = confirmed_examples(table1_ds)
    assert sorted(e.id for e in gold) == ["table1-0000.al.1", "table1-0001.bo.1"]
    assert all(e.kb is not None for e in gold)
    # training takes folders beside files; ids stay unique
    path = table1_ds.parent / "export.jsonl"
    write_dataset(path, gold)
    both = load_training_data([table1_ds, path])
    assert len(both.examples) == 4 and len({e.id for e in both.examples}) == 4
    assert all(both.kb_of(e).ids for e in both.examples)


def test_check_lf_as_typed(table1_kb: KnowledgeBase) -> None:
    ok = check_lf("lambda z. exists y. drink(z) & left_rel(z, y) & food(y)", table1_kb)
    assert ok.grounding == (1, 6) and ok.warnings == ()
    assert check_lf("lambda x. ice_tea(x)", table1_kb).grounding == (2,)
    assert check_lf("lambda x. spaceship(x)", table1_kb).warnings[0].startswith("spaceship")
    for bad, why in [("lambda x. drink(x", "not a logical form"),
                     ("lambda x. drink(y)", "free variable y"),
                     ('drink("amsa")', "type <e,t>"),
                     ("lambda x. left_rel(x)", "takes 2 arguments"),
                     ("lambda x. drink(x, x)", "takes 1 argument"),
                     ("", "empty"), ("lambda x. drink(x) " * 200, "at most")]:
        with pytest.raises(LFCheckError, match=why):
            check_lf(bad, table1_kb)


def test_the_parser_proposes(table1_kb: KnowledgeBase) -> None:
    parser = SemanticParser.default()
    p = propose(parser, "I want the drink to the left of a food", table1_kb)
    assert p.lf == LF and p.grounding == (1, 6) and p.complete
    none = propose(parser, "qqq zzz", table1_kb)
    assert none.lf is None and none.reason
    with pytest.raises(LFCheckError, match="at most"):
        propose(parser, "x" * 501, table1_kb)


def test_split_by_scene_keeps_scenes_whole_and_is_stable() -> None:
    from annotate.descriptions import split_by_scene

    items = [Example(id=f"{s}.{k}", scene_id=f"scene-{s}", sentence="x", lf="lambda x. a(x)",
                     grounding=(), split="dev" if s == 0 else None)
             for s in range(40) for k in range(3)]
    split = split_by_scene(items, 0.25, seed=1)
    by_scene: dict[str, set[str | None]] = {}
    for ex in split:
        by_scene.setdefault(ex.scene_id, set()).add(ex.split)
    assert all(len(v) == 1 for v in by_scene.values())  # a scene is on one side
    assert by_scene["scene-0"] == {"dev"}  # a split already given is kept
    tests = sum(v == {"test"} for v in by_scene.values())
    assert 4 <= tests <= 18  # about a quarter of 39 scenes
    assert split_by_scene(items[3:], 0.25, seed=1) == split[3:]  # stable
    assert split_by_scene(items, 0.25, seed=2) != split
    with pytest.raises(DatasetError, match=r"\[0, 1\]"):
        split_by_scene(items, 1.5)
