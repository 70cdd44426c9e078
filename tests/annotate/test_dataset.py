"""The WEG dataset format: round trips JSONL <-> Parquet, validation messages, KB refs."""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from annotate.dataset import (
    DATASET_FORMAT,
    DatasetError,
    Example,
    by_split,
    dumps_jsonl,
    from_frame,
    loads_jsonl,
    read_dataset,
    read_jsonl,
    read_parquet,
    to_frame,
    write_dataset,
    write_jsonl,
    write_parquet,
)
from annotate.errors import AnnotateError
from annotate.kb_lookup import KBResolver, externalise_kbs
from pipeline.language import UserAct


@pytest.fixture()
def examples(table1_kb):
    return [
        Example.create(id="t1-0", scene_id="table1", sentence="I want food",
                       lf="lambda x. food(x)", grounding=[8, 3], kb=table1_kb,
                       annotator="paper", split="train", family="bare",
                       template="bare|frame.i-want", act=UserAct.REQUEST, tags=("frame=i-want",)),
        Example.create(id="t1-1", scene_id="table1", sentence="The food is below a box",
                       lf="lambda x. exists y. food(x) & below_rel(x, y) & box(y)",
                       grounding={3}, kb=table1_kb, annotator="paper", act="inform"),
        Example.create(id="t1-2", scene_id="table1", sentence="bring me the ice tea",
                       lf="lambda x. ice_tea(x)", grounding=[2], kb_ref="kbs/table1.json",
                       annotator="human:alice", split="test"),
        Example.create(id="t1-3", scene_id="table1", sentence="the drink left of a can",
                       lf="lambda x. exists y. drink(x) & left_rel(x, y) & can(y)",
                       grounding=(1, 2), annotator="human:bob"),
        Example.create(id="t1-4", scene_id="table1", sentence="the can on the water",
                       lf="lambda x. exists y. can(x) & above_rel(x, y) & water(y)",
                       grounding=(), kb=table1_kb),
    ]


@pytest.mark.parametrize("suffix", [".jsonl", ".ndjson", ".parquet", ".pq"])
def test_round_trip_by_suffix(tmp_path: Path, examples, suffix: str) -> None:
    path = tmp_path / f"data{suffix}"
    assert write_dataset(path, examples) == len(examples)
    assert read_dataset(path) == examples


def test_jsonl_to_parquet_to_jsonl_is_byte_identical(tmp_path: Path, examples) -> None:
    write_jsonl(tmp_path / "a.jsonl", examples)
    write_parquet(tmp_path / "a.parquet", read_jsonl(tmp_path / "a.jsonl"))
    write_jsonl(tmp_path / "b.jsonl", read_parquet(tmp_path / "a.parquet"))
    assert (tmp_path / "a.jsonl").read_bytes() == (tmp_path / "b.jsonl").read_bytes()


def test_frame_schema_and_round_trip(examples) -> None:
    frame = to_frame(examples)
    assert frame.height == len(examples)
    assert frame.schema["grounding"] == pl.List(pl.Int64)
    assert frame.filter(pl.col("split") == "train")["id"].to_list() == ["t1-0"]
    assert from_frame(frame) == examples


def test_parquet_carries_the_format(tmp_path: Path, examples) -> None:
    write_parquet(tmp_path / "a.parquet", examples)
    assert pl.read_parquet_metadata(tmp_path / "a.parquet")["format"] == DATASET_FORMAT


def test_jsonl_lines_are_documented_json(tmp_path: Path, examples) -> None:
    write_jsonl(tmp_path / "a.jsonl", examples)
    lines = (tmp_path / "a.jsonl").read_text().splitlines()
    assert len(lines) == len(examples)
    first = json.loads(lines[0])
    assert first["format"] == DATASET_FORMAT
    assert first["grounding"] == [3, 8]
    assert first["kb"]["format"] == "kejia.kb/1"
    third = json.loads(lines[2])
    assert "kb" not in third and third["kb_ref"] == "kbs/table1.json"
    assert (tmp_path / "a.jsonl").read_text(encoding="utf-8") == dumps_jsonl(examples)


def test_the_act_is_a_user_act_written_as_its_string(tmp_path: Path, examples) -> None:
    assert examples[0].act is UserAct.REQUEST and examples[1].act is UserAct.INFORM
    assert [json.loads(x).get("act") for x in dumps_jsonl(examples).splitlines()[:2]] == [
        "request", "inform"]
    again = loads_jsonl(dumps_jsonl(examples))
    assert again[1].act is UserAct.INFORM
    write_parquet(tmp_path / "a.parquet", examples)
    assert pl.read_parquet(tmp_path / "a.parquet")["act"].to_list()[:2] == ["request", "inform"]
    assert read_parquet(tmp_path / "a.parquet")[0].act is UserAct.REQUEST


@pytest.mark.parametrize("name", ["missing.jsonl", "missing.parquet"])
def test_a_missing_file_is_a_dataset_error_naming_it(tmp_path: Path, name: str) -> None:
    with pytest.raises(DatasetError, match=f"{name}: cannot read the dataset"):
        read_dataset(tmp_path / name)


def test_blank_lines_are_ignored(examples) -> None:
    text = "\n".join(json.dumps(e.to_json_dict()) for e in examples[:2])
    assert loads_jsonl("\n" + text.replace("\n", "\n\n") + "\n\n") == examples[:2]


def _line(**change) -> str:
    data = {"id": "e1", "scene_id": "s", "sentence": "I want food",
            "lf": "lambda x. food(x)", "grounding": [3]}
    data.update(change)
    for k, v in list(data.items()):
        if v is _DROP:
            del data[k]
    return json.dumps(data)


_DROP = object()


@pytest.mark.parametrize(("line", "needle"), [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "expected a JSON object"),
    (_line(sentence=_DROP), "missing required field 'sentence'"),
    (_line(grounding=_DROP), "missing required field 'grounding'"),
    (_line(grounding="3"), "field 'grounding' must be a list of integer"),
    (_line(grounding=[3, True]), "field 'grounding' must be a list of integer"),
    (_line(grounding=[3, 3]), "repeats an object id"),
    (_line(lf="lambda x. food(x"), "field 'lf' is not a logical form"),
    (_line(lf="lambda x. left_rel(x, amsa)"), "field 'lf' has free variable(s) amsa"),
    (_line(sentence="  "), "field 'sentence' must be a non-empty string"),
    (_line(scene_id=7), "field 'scene_id' must be a string"),
    (_line(act="command"), "field 'act' must be one of"),
    (_line(split="my split"), "field 'split' must be a label"),
    (_line(tags="a"), "field 'tags' must be a list of strings"),
    (_line(format="kejia.weg/9"), "unsupported dataset format"),
    (_line(colour="red"), "unknown field(s) ['colour']"),
    (_line(kb={"objects": "x"}), "field 'kb'"),
    (_line(kb={"format": "kejia.kb/1",
               "objects": [{"id": 1, "name": "a", "categories": ["food"]}]}),
     "names object(s) [3] that are not in the example's knowledge base"),
    (_line(kb={"format": "kejia.kb/1", "objects": [{"id": 3, "name": "a", "categories": []}]},
           kb_ref="x.json"), "are exclusive"),
])
def test_validation_names_line_and_field(line: str, needle: str) -> None:
    good = _line(id="e0")
    with pytest.raises(DatasetError) as info:
        loads_jsonl(good + "\n\n" + line + "\n", "data.jsonl")
    message = str(info.value)
    assert message.startswith("data.jsonl:3: "), message
    assert needle in message, message


def test_errors_derive_from_the_package_root() -> None:
    assert issubclass(DatasetError, AnnotateError)


def test_duplicate_ids_are_rejected() -> None:
    with pytest.raises(DatasetError, match="'e1' is used twice"):
        loads_jsonl(_line() + "\n" + _line() + "\n")


def test_parquet_row_errors_name_the_row(examples) -> None:
    frame = to_frame(examples).with_columns(
        pl.when(pl.col("id") == "t1-1").then(pl.lit("lambda x.")).otherwise(pl.col("lf"))
        .alias("lf"))
    with pytest.raises(DatasetError, match=r"^f\.parquet: row 1: field 'lf'"):
        from_frame(frame, "f.parquet")


def test_parquet_unknown_and_missing_columns(examples) -> None:
    frame = to_frame(examples)
    with pytest.raises(DatasetError, match="unknown column"):
        from_frame(frame.with_columns(pl.lit(1).alias("extra")))
    with pytest.raises(DatasetError, match="missing required column"):
        from_frame(frame.drop("lf"))


def test_not_parquet_and_unknown_suffix(tmp_path: Path) -> None:
    bad = tmp_path / "x.parquet"
    bad.write_text("hello")
    with pytest.raises(DatasetError, match="not a readable Parquet"):
        read_parquet(bad)
    with pytest.raises(DatasetError, match="unknown dataset file type"):
        read_dataset(tmp_path / "x.csv")


def test_failed_write_leaves_no_file(tmp_path: Path, examples) -> None:
    target = tmp_path / "d.jsonl"
    with pytest.raises(DatasetError):
        write_jsonl(target, [examples[0], examples[0]])
    assert list(tmp_path.iterdir()) == []


def test_kb_resolver_inline_ref_and_table(tmp_path: Path, examples, table1_kb) -> None:
    (tmp_path / "kbs").mkdir()
    (tmp_path / "kbs" / "table1.json").write_text(table1_kb.dumps())
    resolve = KBResolver.for_dataset(tmp_path / "d.jsonl", table={"table1": table1_kb})
    for ex in examples:
        assert resolve(ex) == table1_kb
    with pytest.raises(DatasetError, match="not in the KB table"):
        KBResolver(tmp_path)(examples[3])
    with pytest.raises(DatasetError, match="cannot read"):
        KBResolver(tmp_path / "elsewhere")(examples[2])


def test_externalise_kbs_round_trip(tmp_path: Path, examples, table1_kb) -> None:
    moved = externalise_kbs(examples, tmp_path / "kbs", base_dir=tmp_path)
    assert all(e.kb is None for e in moved)
    assert moved[0].kb_ref == "kbs/table1.json"
    write_jsonl(tmp_path / "d.jsonl", moved)
    back = read_jsonl(tmp_path / "d.jsonl")
    resolve = KBResolver.for_dataset(tmp_path / "d.jsonl", table={"table1": table1_kb})
    assert [resolve(e) for e in back] == [table1_kb] * len(back)


def test_by_split_groups_in_order(examples) -> None:
    groups = by_split(examples)
    assert [e.id for e in groups["train"]] == ["t1-0"]
    assert [e.id for e in groups["test"]] == ["t1-2"]
    assert [e.id for e in groups[None]] == ["t1-1", "t1-3", "t1-4"]


_labels = st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_.:=/+|-]{0,12}", fullmatch=True)
_texts = st.text(min_size=1, max_size=40).filter(lambda s: s.strip() != "")


@st.composite
def _examples(draw, kb):
    n = draw(st.integers(0, 5))
    out = []
    for i in range(n):
        ids = draw(st.sets(st.sampled_from(kb.ids), max_size=4))
        inline = draw(st.booleans())
        out.append(Example.create(
            id=f"{draw(_labels)}-{i}", scene_id=draw(_texts), sentence=draw(_texts),
            lf=draw(st.sampled_from(["lambda x. food(x)", "lambda x. ice_tea(x)",
                                     "lambda x. exists y. drink(x) & left_rel(x, y) & "
                                     "food(y)"])),
            grounding=ids, kb=kb if inline else None,
            kb_ref=None if inline else draw(st.sampled_from([None, "kbs/a.json"])),
            annotator=draw(_texts), split=draw(st.none() | _labels),
            family=draw(st.none() | _labels), template=draw(st.none() | _labels),
            act=draw(st.sampled_from([None, *UserAct])),
            tags=tuple(draw(st.lists(_labels, max_size=3)))))
    return out


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_property_round_trip_jsonl_and_parquet(tmp_path_factory, table1_kb, data) -> None:
    examples = data.draw(_examples(table1_kb))
    d = tmp_path_factory.mktemp("rt")
    write_jsonl(d / "a.jsonl", examples)
    write_parquet(d / "a.parquet", examples)
    assert read_jsonl(d / "a.jsonl") == examples
    assert read_parquet(d / "a.parquet") == examples


@pytest.mark.parametrize("text", ["a\u2028b", "x\x85y", "\x1cz", "line\r\nbreak", 'say "hi"',
                                  "ünïcødé ✓"])
def test_unusual_characters_round_trip(tmp_path: Path, text: str) -> None:
    ex = Example.create(id="u", scene_id=text, sentence=text, lf="lambda x. food(x)",
                        grounding=[], annotator=text)
    write_jsonl(tmp_path / "u.jsonl", [ex])
    assert len((tmp_path / "u.jsonl").read_bytes().split(b"\n")) == 2
    assert read_jsonl(tmp_path / "u.jsonl") == [ex]


def test_written_files_have_ordinary_permissions(tmp_path: Path, examples) -> None:
    import os
    import stat

    mask = os.umask(0o022)
    try:
        write_dataset(tmp_path / "p.jsonl", examples)
        write_dataset(tmp_path / "p.parquet", examples)
    finally:
        os.umask(mask)
    for name in ("p.jsonl", "p.parquet"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644


def test_writing_makes_parent_folders_and_names_the_file_on_failure(tmp_path: Path,
                                                                   examples) -> None:
    deep = tmp_path / "a" / "b" / "d.jsonl"
    assert write_dataset(deep, examples) == len(examples)
    assert read_dataset(deep) == examples
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(DatasetError, match=r"file/d\.jsonl: cannot write the dataset"):
        write_dataset(blocker / "d.jsonl", examples)
    (tmp_path / "folder.jsonl").mkdir()
    with pytest.raises(DatasetError, match=r"folder\.jsonl: cannot write the dataset"):
        write_dataset(tmp_path / "folder.jsonl", examples)  # a folder is not a dataset file
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left behind
