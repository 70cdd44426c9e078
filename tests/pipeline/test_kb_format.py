"""The strict ``kejia.kb/1`` reader, and the shipped JSON Schema agreeing with it."""

from __future__ import annotations

import copy
import json
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline import kb_format
from pipeline.errors import KBError, KBFormatError
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.kb_format import MAX_ID, kb_from_json_dict

SCHEMA = json.loads(resources.files("pipeline").joinpath("kb.schema.json").read_text())
VALIDATOR = jsonschema.Draft202012Validator(SCHEMA)


def _doc(*objects: dict[str, Any], **root: Any) -> dict[str, Any]:
    return {"format": "kejia.kb/1", "objects": list(objects), **root}


def _pair(**extra: Any) -> dict[str, Any]:
    """Two objects, 1 left of 2, with whatever ``extra`` fields object 1 gets."""
    return _doc({"id": 1, "name": "a", "relations": {"left": [2]}, **extra},
                {"id": 2, "name": "b"})


def _python_verdict(doc: Any) -> str:
    """``valid``, ``format`` (a KBFormatError: the schema's level) or ``semantic``."""
    try:
        kb_from_json_dict(doc)
    except KBFormatError:
        return "format"
    except KBError:
        return "semantic"
    return "valid"


def _table1(path: Path) -> dict[str, Any]:
    return json.loads(path.read_text())


def test_the_schema_is_a_valid_draft_2020_12_schema() -> None:
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["properties"]["format"]["const"] == "kejia.kb/1"
    assert set(SCHEMA["$defs"]["object"]["properties"]) == set(kb_format.OBJECT_FIELDS)
    assert set(SCHEMA["properties"]) == set(kb_format.ROOT_FIELDS)
    rels = SCHEMA["$defs"]["object"]["properties"]["relations"]["properties"]
    assert set(rels) == {r.value for r in Relation}


VALID = {
    "table1-like": _pair(categories=["drink", "box"], confidence=0.5),
    "no frame": _pair(),
    "frame": _pair() | {"frame": "base_link"},
    "no objects": _doc(),
    "an integral float id": _doc({"id": 4.0, "name": "a"}),
    "id 0 and the largest id": _doc({"id": 0, "name": "a"}, {"id": MAX_ID, "name": "b"}),
    "geometry at the limits": _doc({"id": 1, "name": "a", "position": [-1000, 0.5, 1000],
                                   "size": [0, 0.07, 1000.0]}),
    "confidence 0 and 1": _doc({"id": 1, "name": "a", "confidence": 0},
                               {"id": 2, "name": "b", "confidence": 1}),
    "probabilities": _pair(relation_probabilities={"left": {"2": 0.25}}),
    "empty rows": _pair(relations={"left": [2], "above": []}, relation_probabilities={}),
    "unicode name": _doc({"id": 1, "name": "drínk 饮料"}),
}

# Each: the document and the path the error must name.
INVALID = {
    "a row that is a string": (_pair(relations={"behind": "23"}), "objects[0].relations.behind"),
    "a string id in a row": (_pair(relations={"left": ["2"]}), "objects[0].relations.left[0]"),
    "a fractional id": (_doc({"id": 4.9, "name": "a"}), "objects[0].id"),
    "a boolean id": (_doc({"id": True, "name": "a"}), "objects[0].id"),
    "a negative id": (_doc({"id": -1, "name": "a"}), "objects[0].id"),
    "an id over 32 bits": (_doc({"id": MAX_ID + 1, "name": "a"}), "objects[0].id"),
    "a boolean in a row": (_pair(relations={"left": [True]}), "objects[0].relations.left[0]"),
    "a duplicate in a row": (_doc({"id": 1, "name": "a", "relations": {"left": [2, 2]}},
                                  {"id": 2, "name": "b"}), "objects[0].relations.left[1]"),
    "no format": ({"objects": []}, ""),
    "another format": ({"format": "kejia.kb/2", "objects": []}, "format"),
    "another frame": (_doc(frame="map"), "frame"),
    "no objects": ({"format": "kejia.kb/1"}, ""),
    "objects not a list": (_doc() | {"objects": {"1": {}}}, "objects"),
    "a root field": (_doc(stamp=3), ""),
    "an object field": (_pair(colour="red"), "objects[0]"),
    "an unknown relation": (_pair(relations={"near": [2]}), "objects[0].relations"),
    "no id": (_doc({"name": "a"}), "objects[0]"),
    "no name": (_doc({"id": 1}), "objects[0]"),
    "an empty name": (_doc({"id": 1, "name": ""}), "objects[0].name"),
    "a long name": (_doc({"id": 1, "name": "x" * 257}), "objects[0].name"),
    "a number as name": (_doc({"id": 1, "name": 7}), "objects[0].name"),
    "a category twice": (_doc({"id": 1, "name": "a", "categories": ["food", "food"]}),
                         "objects[0].categories[1]"),
    "a category not a string": (_doc({"id": 1, "name": "a", "categories": [1]}),
                                "objects[0].categories[0]"),
    "too many categories": (_doc({"id": 1, "name": "a",
                                  "categories": [f"c{i}" for i in range(33)]}),
                            "objects[0].categories"),
    "confidence over 1": (_pair(confidence=1.5), "objects[0].confidence"),
    "confidence below 0": (_pair(confidence=-0.01), "objects[0].confidence"),
    "confidence a string": (_pair(confidence="0.5"), "objects[0].confidence"),
    "confidence true": (_pair(confidence=True), "objects[0].confidence"),
    "a position of two": (_pair(position=[1, 2]), "objects[0].position"),
    "a position far away": (_pair(position=[0, 0, 1000.5]), "objects[0].position[2]"),
    "a negative size": (_pair(size=[0.1, -0.1, 0.1]), "objects[0].size[1]"),
    "a string coordinate": (_pair(size=[0.1, "0.1", 0.1]), "objects[0].size[1]"),
    "infinity": (_pair(size=[0.1, float("inf"), 0.1]), "objects[0].size[1]"),
    "a probability over 1": (_pair(relation_probabilities={"left": {"2": 1.5}}),
                             'objects[0].relation_probabilities.left["2"]'),
    "a probability key not an id": (_pair(relation_probabilities={"left": {"02": 0.5}}),
                                    "objects[0].relation_probabilities.left"),
    "a probability key over 32 bits": (
        _pair(relation_probabilities={"left": {"2147483648": 0.5}}),
        "objects[0].relation_probabilities.left"),
    "probabilities as a list": (_pair(relation_probabilities={"left": [0.5]}),
                                "objects[0].relation_probabilities.left"),
    "probabilities of an unknown relation": (
        _pair(relation_probabilities={"near": {"2": 0.5}}), "objects[0].relation_probabilities"),
    "nesting where an id goes": (_doc({"id": [1], "name": "a"}), "objects[0].id"),
    "nesting deeper than the form": (_doc({"id": [[[1]]], "name": "a"}),
                                     "objects[0].id[0][0]"),
    "a document that is a list": ([], ""),
}

# Valid for the schema, rejected by the loader (what JSON Schema cannot express).
SEMANTIC = {
    "a duplicate id": (_doc({"id": 1, "name": "a"}, {"id": 1, "name": "b"}), "objects[1].id"),
    "an unknown object in a row": (_doc({"id": 1, "name": "a", "relations": {"behind": [9]}}),
                                   "objects[0].relations.behind[0]"),
    "an object related to itself": (_doc({"id": 1, "name": "a", "relations": {"left": [1]}}),
                                    "objects[0].relations.left[0]"),
    "a probability for an unrelated pair": (
        _pair(relation_probabilities={"right": {"2": 0.5}}),
        'objects[0].relation_probabilities.right["2"]'),
    "a probability for an unknown object": (
        _pair(relation_probabilities={"left": {"7": 0.5}}),
        'objects[0].relation_probabilities.left["7"]'),
    "contradictory relations": (_doc({"id": 1, "name": "a", "relations": {"left": [2]}},
                                     {"id": 2, "name": "b", "relations": {"left": [1]}}),
                                "contradictory"),
    "a pair's two probabilities differ": (
        _doc({"id": 1, "name": "a", "relations": {"left": [2]},
              "relation_probabilities": {"left": {"2": 0.5}}},
             {"id": 2, "name": "b", "relation_probabilities": {"right": {"1": 0.6}},
              "relations": {"right": [1]}}), "two probabilities"),
}


@pytest.mark.parametrize("name", sorted(VALID))
def test_valid_documents_pass_both(name: str) -> None:
    doc = VALID[name]
    assert VALIDATOR.is_valid(doc), list(VALIDATOR.iter_errors(doc))
    kb = kb_from_json_dict(doc)
    assert KnowledgeBase.loads(kb.dumps()) == kb


@pytest.mark.parametrize("name", sorted(INVALID))
def test_invalid_documents_fail_both_with_the_path(name: str) -> None:
    doc, path = INVALID[name]
    assert not VALIDATOR.is_valid(doc)
    with pytest.raises(KBFormatError) as info:
        kb_from_json_dict(doc)
    assert info.value.path == path, str(info.value)
    assert str(info.value).startswith(f"{path}: " if path else "")


@pytest.mark.parametrize("name", sorted(SEMANTIC))
def test_what_the_schema_cannot_say_is_still_rejected(name: str) -> None:
    doc, needle = SEMANTIC[name]
    assert VALIDATOR.is_valid(doc), list(VALIDATOR.iter_errors(doc))
    with pytest.raises(KBError) as info:
        kb_from_json_dict(doc)
    assert not isinstance(info.value, KBFormatError)
    assert needle in str(info.value)


def test_table1_passes_both(table1_kb_path: Path) -> None:
    doc = _table1(table1_kb_path)
    assert VALIDATOR.is_valid(doc)
    assert _python_verdict(doc) == "valid"


_JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 2**32) | st.sampled_from([0.0, 0.5, 1.0, 4.0])
    | st.floats(-2000, 2000, allow_nan=False) | st.text(max_size=5)
    | st.sampled_from(["2", "behind", "left", "kejia.kb/1", "base_link", ""]),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(
        st.sampled_from(["id", "name", "left", "2", "x", "format", "objects", "confidence"]),
        inner, max_size=3),
    max_leaves=6)


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _paths(v, (*prefix, i))
    return out


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_schema_and_loader_agree_on_damaged_documents(data: st.DataObject) -> None:
    """Replace, drop or add one value anywhere in a valid document: the schema accepts the
    result exactly when the loader raises no format error."""
    base = _doc({"id": 1, "name": "amsa", "categories": ["drink"], "confidence": 1.0,
                 "position": [0.5, 0.1, 0.8], "size": [0.07, 0.07, 0.2],
                 "relations": {"behind": [2, 3], "left": [3]},
                 "relation_probabilities": {"behind": {"2": 0.9}}},
                {"id": 2, "name": "water", "relations": {"front": [1]}},
                {"id": 3, "name": "pretz"}, frame="base_link")
    doc = copy.deepcopy(base)
    path = data.draw(st.sampled_from(_paths(doc)))
    how = data.draw(st.sampled_from(["replace", "drop", "add"]))
    if path == ():
        doc = data.draw(_JSON)
    else:
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        if how == "replace":
            parent[path[-1]] = data.draw(_JSON)
        elif how == "drop":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[data.draw(st.sampled_from(["colour", "id", "near", "left", "9", "frame"]))] \
                = data.draw(_JSON)
        else:
            parent.insert(path[-1], data.draw(_JSON))
    verdict = _python_verdict(doc)
    assert VALIDATOR.is_valid(doc) == (verdict != "format"), (doc, verdict)


def test_kb_with_probabilities_round_trips() -> None:
    kb = KnowledgeBase.create(
        [KBObject(1, "a", ()), KBObject(2, "b", ()), KBObject(3, "c", ())],
        {Relation.LEFT: [(1, 2), (1, 3)], Relation.ABOVE: [(3, 2)]},
        {Relation.LEFT: {(1, 2): 0.75}, Relation.BELOW: {(2, 3): 0.5}})
    assert kb.probability(Relation.RIGHT, 2, 1) == 0.75
    assert kb.probability(Relation.ABOVE, 3, 2) == 0.5
    assert kb.probability(Relation.LEFT, 1, 3) == 1.0  # related, no probability given
    assert kb.probability(Relation.LEFT, 2, 1) == 0.0  # not related
    again = KnowledgeBase.loads(kb.dumps())
    assert again == kb and again.probabilities == kb.probabilities
    doc = kb.to_json_dict()
    assert VALIDATOR.is_valid(doc)
    assert doc["objects"][1]["relation_probabilities"] == {"right": {"1": 0.75},
                                                            "below": {"3": 0.5}}


@pytest.mark.parametrize(("text", "needle"), [
    ('{"format": "kejia.kb/1", "objects": [{"id": 1, "name": "a", "confidence": NaN}]}',
     "NaN is not a JSON number"),
    ('{"format": "kejia.kb/1", "objects": [{"id": 1, "name": "a", "id": 2}]}',
     "duplicate key 'id'"),
    ('{"format": "kejia.kb/1", "objects": [{"id": 1' + "0" * 5000 + ', "name": "a"}]}',
     "not valid JSON"),
    ("[" * 5000 + "]" * 5000, "nested far deeper"),
    ('{"format": "kejia.kb/1", "objects": ' + "[" * 50 + "]" * 50 + "}",
     "nested deeper than a knowledge base may be (5 levels)"),
    ("not json", "not valid JSON"),
    ('{"format": "kejia.kb/1", "objects": [{"id": 1, "name": "a", "confidence": 1e400}]}',
     "objects[0].confidence: must be a number in [0, 1], not inf"),
])
def test_bad_texts_are_one_clear_error(text: str, needle: str) -> None:
    with pytest.raises(KBFormatError) as info:
        KnowledgeBase.loads(text)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_binary_and_oversized_inputs(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(KBFormatError, match="NUL bytes"):
        KnowledgeBase.loads(b"\x89MCAP0\r\n\x01\x00\x00")
    with pytest.raises(KBFormatError, match="not UTF-8 at byte 1"):
        KnowledgeBase.loads(b"{\xff}")
    monkeypatch.setattr(kb_format, "MAX_KB_CHARS", 100)
    with pytest.raises(KBFormatError, match="larger than a knowledge base may be"):
        KnowledgeBase.loads(json.dumps(_doc(*({"id": i, "name": "x"} for i in range(10)))))


def test_too_many_objects(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kb_format, "MAX_OBJECTS", 3)
    with pytest.raises(KBFormatError, match="objects: 4 entries, more than the limit of 3"):
        kb_from_json_dict(_doc(*({"id": i, "name": "x"} for i in range(4))))


_CHILD = r"""
import json, resource, sys
resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
from pipeline.errors import KBError
from pipeline.kb import KnowledgeBase
out = []
for path in sys.argv[1:]:
    try:
        KnowledgeBase.loads(open(path, "rb").read())
        out.append("ok")
    except KBError as err:
        out.append(type(err).__name__ + ": " + str(err))
# VmHWM: this image's peak resident memory (ru_maxrss would carry the forking parent's)
with open("/proc/self/status") as status:
    out.append(next(int(line.split()[1]) for line in status if line.startswith("VmHWM:")))
print(json.dumps(out))
"""


@pytest.mark.slow
def test_hostile_kb_files_stay_under_the_memory_bound(tmp_path: Path) -> None:
    """Files built to exhaust memory get a one-line error within 1 GiB of address space,
    peaking under the documented 512 MiB."""
    import subprocess
    import sys

    big = kb_format.MAX_KB_CHARS
    head = '{"format": "kejia.kb/1", "objects": ['
    files = {
        "containers": head + ",".join(["{}"] * (big // 3 - 20)) + "]}",
        "row": head + '{"id": 1, "name": "a", "relations": {"left": ['
               + ",".join(["1234567"] * (big // 8 - 20)) + "]}}]}",
        "strings": head + '{"id": 1, "name": "a", "categories": ['
                   + ",".join(['"a"'] * (big // 4 - 20)) + "]}]}",
        "nesting": "[" * (big // 2) + "]" * (big // 2),
        "too large": " " * (big + 1),
        "valid": json.dumps(_doc(*({"id": i, "name": f"o{i}", "relations": {
            "left": list(range(i + 1, min(2000, i + 40)))}} for i in range(2000)))),
    }
    paths = []
    for name, text in files.items():
        path = tmp_path / f"{name.replace(' ', '_')}.json"
        path.write_text(text)
        paths.append(str(path))
    repo = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", _CHILD, *paths], capture_output=True,
                          text=True, cwd=repo, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    *results, peak_kib = json.loads(done.stdout)
    verdicts = dict(zip(files, results, strict=True))
    assert verdicts["valid"] == "ok"
    for name in ("containers", "row", "strings", "nesting", "too large"):
        assert verdicts[name].startswith("KBFormatError: "), (name, verdicts[name])
        assert "\n" not in verdicts[name]
    assert peak_kib < 512 * 1024, peak_kib


def test_too_many_relation_pairs_and_characters(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kb_format, "MAX_RELATION_PAIRS", 3)
    doc = _doc({"id": 1, "name": "a", "relations": {"left": [2, 3]}},
               {"id": 2, "name": "b", "relations": {"left": [3]}},
               {"id": 3, "name": "c", "relations": {"above": [1]}})
    with pytest.raises(KBError, match=r"^objects\[2\]\.relations\.above: more than 3 relation"):
        kb_from_json_dict(doc)
    text = json.dumps(_pair(categories=["a", "b"]))
    assert KnowledgeBase.loads(text)
    for name, count, what in (("MAX_CONTAINERS", 7, "brackets"), ("MAX_COMMAS", 7, "commas"),
                              ("MAX_QUOTES", 28, "quotes")):
        with monkeypatch.context() as m:
            m.setattr(kb_format, name, count - 1)
            with pytest.raises(KBFormatError, match=f"^{count} {what}: more than a knowledge "
                                                    "base within the limits has"):
                KnowledgeBase.loads(text)


def test_exactly_the_limit_of_closed_relation_pairs_loads(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # 1 left of 2 is one pair in the document and two once closed (2 right of 1): the
    # limit counts what the KB's own JSON form lists, and a KB at the limit is within it
    monkeypatch.setattr(kb_format, "MAX_RELATION_PAIRS", 2)
    kb = kb_from_json_dict(_pair())
    assert sum(len(kb.pairs(r)) for r in Relation) == 2
    monkeypatch.setattr(kb_format, "MAX_RELATION_PAIRS", 1)
    with pytest.raises(KBError, match=r"^objects: 2 relation pairs with their inverses, more "
                                      r"than the limit of 1 "):
        kb_from_json_dict(_pair())


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_damaged_texts_load_or_fail_cleanly(data: st.DataObject) -> None:
    """Byte flips, cuts and insertions in the Table 1 file: a KB or a one-line KBError."""
    text = bytearray((Path(__file__).resolve().parents[2] / "recordings"
                      / "table1_kb.json").read_bytes())
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(0, len(text) - 1))
        how = data.draw(st.sampled_from(["flip", "cut", "insert"]))
        if how == "flip":
            text[at] ^= 1 << data.draw(st.integers(0, 7))
        elif how == "cut":
            del text[at:]
        else:
            text[at:at] = data.draw(st.binary(min_size=1, max_size=4))
        if not text:
            text = bytearray(b" ")
    try:
        kb = KnowledgeBase.loads(bytes(text))
    except KBError as err:
        assert "\n" not in str(err)
    else:
        assert KnowledgeBase.loads(kb.dumps()) == kb


def test_the_schema_states_the_same_limits() -> None:
    obj = SCHEMA["$defs"]["object"]["properties"]
    assert SCHEMA["properties"]["objects"]["maxItems"] == kb_format.MAX_OBJECTS
    assert SCHEMA["$defs"]["id"]["maximum"] == MAX_ID
    assert obj["name"]["maxLength"] == kb_format.MAX_NAME_CHARS
    assert obj["categories"]["maxItems"] == kb_format.MAX_CATEGORIES
    assert obj["categories"]["items"]["maxLength"] == kb_format.MAX_CATEGORY_CHARS
    assert obj["position"]["items"]["maximum"] == kb_format.MAX_COORDINATE_M
    for rel in Relation:
        assert obj["relations"]["properties"][rel.value]["maxItems"] == kb_format.MAX_OBJECTS
        probs = obj["relation_probabilities"]["properties"][rel.value]
        assert probs["maxProperties"] == kb_format.MAX_OBJECTS


@pytest.mark.slow
def test_a_kb_at_every_limit_round_trips() -> None:
    """The largest KB the limits allow (longest names, most categories, 10-digit ids,
    the most relation pairs, each with a probability) writes a text that reads back."""
    n = kb_format.MAX_OBJECTS
    per = kb_format.MAX_RELATION_PAIRS // (2 * n)  # one-way pairs per object
    ids = [MAX_ID - i for i in range(n)]
    objects = [KBObject(oid, ("n" * (kb_format.MAX_NAME_CHARS - 5)) + f"{k:05d}",
                        tuple(f"{c:02d}" + "c" * (kb_format.MAX_CATEGORY_CHARS - 2)
                              for c in range(kb_format.MAX_CATEGORIES)),
                        (-999.1234567890123, 0.1234567890123456, 999.1234567890123),
                        (0.1234567890123456,) * 3, 0.12345678901234568)
               for k, oid in enumerate(ids)]
    left = [(ids[k], ids[j]) for k in range(n) for j in range(k + 1, min(n, k + 1 + per))]
    kb = KnowledgeBase.create(objects, {Relation.LEFT: left},
                              {Relation.LEFT: dict.fromkeys(left, 0.12345678901234568)})
    text = kb.dumps()
    assert len(text) <= kb_format.MAX_KB_CHARS
    assert KnowledgeBase.loads(text) == kb
