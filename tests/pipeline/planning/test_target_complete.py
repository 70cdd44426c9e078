"""resolve_target refuses a reading that left out content words (issue 13)."""

from __future__ import annotations

import pytest

from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.planning import resolve_target
from pipeline.planning.errors import TargetResolutionError


@pytest.mark.parametrize("text, words", [
    ("the beverage to the right of a food", "'beverage'"),
    ("the drink behind the shiny can", "'shiny'"),
    ("the porridge or the flurbish", "'or', 'flurbish'"),
])
def test_incomplete_reading_is_refused(table1_kb: KnowledgeBase, text: str, words: str) -> None:
    res = resolve_target(text, table1_kb)
    assert res.target is None and res.candidates == ()
    assert res.reason is not None and f"did not understand {words}" in res.reason
    with pytest.raises(TargetResolutionError, match="not planning for a partial reading"):
        res.require()


def test_complete_reading_still_resolves(table1_kb: KnowledgeBase) -> None:
    assert resolve_target("the drink to the right of a food", table1_kb).target == 4
    assert resolve_target("um the food below a box please", table1_kb).target == 3


def test_negation_and_superlatives_resolve_or_ask(table1_kb: KnowledgeBase) -> None:
    # issue 13: "not" was skipped and the porridge planned; now it is understood
    assert resolve_target("the food which is not below a box", table1_kb).target == 8
    assert resolve_target("the rightmost snack", table1_kb).target == 7
    res = resolve_target("the leftmost drink", table1_kb)  # the KB cannot order 1 and 6
    assert res.target is None and res.candidates == (1, 6)


def test_a_single_undecided_candidate_is_not_planned_for() -> None:
    # "next to" on a KB without positions: the only can may be meant, but nothing says so
    kb = KnowledgeBase.create([KBObject(1, "water", ("drink", "bottle")),
                               KBObject(2, "coke", ("drink", "can"))],
                              {Relation.LEFT: [(1, 2)]})
    res = resolve_target("the can next to the water", kb)
    assert res.target is None and res.candidates == (2,)
    assert res.reason is not None and "no positions" in res.reason
    with pytest.raises(TargetResolutionError, match="not planning on a guess"):
        res.require()
