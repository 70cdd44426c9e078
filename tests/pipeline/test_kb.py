from __future__ import annotations

import json

import pytest

from pipeline.errors import KBError
from pipeline.kb import KBObject, KnowledgeBase, Relation

TABLE1_ROWS = {
    1: {"behind": {5, 6}, "left": {2, 3, 4}},
    2: {"behind": {6, 7}, "left": {4}, "above": {3}, "right": {1}},
    3: {"behind": {6, 7}, "left": {4}, "below": {2}, "right": {1}},
    4: {"behind": {7, 8}, "right": {2, 3, 1}},
    5: {"front": {1}, "left": {6, 7, 8}},
    6: {"front": {1, 2, 3}, "left": {7, 8}, "right": {5}},
    7: {"front": {2, 3, 4}, "left": {8}, "right": {5, 6}},
    8: {"front": {4}, "right": {5, 6, 7}},
}


def test_table1_file_is_the_papers_table(table1_kb: KnowledgeBase) -> None:
    assert table1_kb.ids == tuple(range(1, 9))
    assert table1_kb.object(3).name == "porridge"
    assert table1_kb.with_category("food") == {3, 8}
    assert table1_kb.with_category("drink") == {1, 2, 4, 6}
    for oid, rows in TABLE1_ROWS.items():
        for rel in Relation:
            assert table1_kb.related(oid, rel) == rows.get(rel.value, set()), (oid, rel)


def test_json_round_trip_is_exact(table1_kb: KnowledgeBase, table1_kb_path) -> None:
    assert table1_kb.dumps() == table1_kb_path.read_text()
    assert KnowledgeBase.loads(table1_kb.dumps()) == table1_kb


def test_geometry_and_awkward_names_round_trip() -> None:
    kb = KnowledgeBase.create(
        [KBObject(7, 'chips, "bbq" [x]', ("snack", "can"), (0.5, -0.1, 0.8), (0.07, 0.07, 0.1),
                  0.75), KBObject(9, "é", ())],
        {Relation.LEFT: [(9, 7)]})
    again = KnowledgeBase.loads(kb.dumps())
    assert again == kb
    assert again.related(7, Relation.RIGHT) == {9}


def test_one_sided_relations_are_closed_under_inverse() -> None:
    kb = KnowledgeBase.create([KBObject(1, "a", ()), KBObject(2, "b", ())],
                              {Relation.ABOVE: [(1, 2)]})
    assert kb.pairs(Relation.BELOW) == {(2, 1)}


@pytest.mark.parametrize(
    ("objects", "relations", "message"),
    [
        ([KBObject(1, "a", ()), KBObject(1, "b", ())], {}, "duplicate"),
        ([KBObject(1, "a", ())], {Relation.LEFT: [(1, 2)]}, "unknown object 2"),
        ([KBObject(1, "a", ())], {Relation.LEFT: [(1, 1)]}, "itself"),
        ([KBObject(1, "a", ()), KBObject(2, "b", ())],
         {Relation.LEFT: [(1, 2)], Relation.RIGHT: [(1, 2)]}, "contradictory"),
    ],
)
def test_invalid_kbs_are_rejected(objects, relations, message) -> None:
    with pytest.raises(KBError, match=message):
        KnowledgeBase.create(objects, relations)


@pytest.mark.parametrize(
    "text",
    ["not json", "[]", json.dumps({"objects": "x"}),
     json.dumps({"format": "other/2", "objects": []}),
     json.dumps({"objects": [{"id": 1, "name": "a", "relations": {"near": [2]}}]}),
     json.dumps({"objects": [{"name": "a"}]})],
)
def test_bad_json_names_the_problem(text: str) -> None:
    with pytest.raises(KBError):
        KnowledgeBase.loads(text)


def test_relation_predicates() -> None:
    assert Relation.LEFT.predicate == "left_rel"
    assert Relation.from_predicate("front_rel") is Relation.FRONT
    with pytest.raises(KBError):
        Relation.from_predicate("near_rel")
