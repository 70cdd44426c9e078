"""resolve_target: an id or a sentence to the one object to plan for, or why not."""

from __future__ import annotations

import pytest

from pipeline.kb import KnowledgeBase
from pipeline.planning import TargetResolution, TargetResolutionError, resolve_target


@pytest.mark.parametrize(("text", "target", "candidates"), [
    ("3", 3, ()),
    (" +4 ", 4, ()),
    ("the food to the left of a drink", 3, (3,)),
    ("the drink to the right of a food", 4, (4,)),
])
def test_one_object(table1_kb: KnowledgeBase, text: str, target: int,
                    candidates: tuple[int, ...]) -> None:
    r = resolve_target(text, table1_kb)
    assert (r.target, r.candidates, r.reason) == (target, candidates, None)
    assert r.require() == target
    assert r.is_id == (not candidates)


def test_several_objects_are_candidates_to_ask_about(table1_kb: KnowledgeBase) -> None:
    r = resolve_target("I want food", table1_kb)
    assert r.target is None and r.candidates == (3, 8)
    assert r.reason is not None and "matches 2 objects: 3 (porridge), 8 (mushroom sauce)" \
        in r.reason
    with pytest.raises(TargetResolutionError) as info:
        r.require()
    assert info.value.candidates == (3, 8)
    assert r.to_json_dict() == {"text": "I want food", "lf": r.lf, "candidates": [3, 8]}


@pytest.mark.parametrize(("text", "words"), [
    ("12", "target 12 is not an object of the knowledge base (objects: 1, 2, 3"),
    ("the can above a box", "no object matches 'the can above a box'"),
    ("qwerty zxcv", "could not parse the target description"),
])
def test_no_object_says_why(table1_kb: KnowledgeBase, text: str, words: str) -> None:
    r = resolve_target(text, table1_kb)
    assert r.target is None and r.reason is not None and words in r.reason
    with pytest.raises(TargetResolutionError, match="^" + words.replace("(", r"\(")):
        r.require()


def test_records_are_frozen(table1_kb: KnowledgeBase) -> None:
    r = resolve_target("3", table1_kb)
    assert r == TargetResolution("3", 3)
    with pytest.raises(AttributeError):
        r.target = 4  # type: ignore[misc]
