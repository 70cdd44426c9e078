"""resolve_target refuses a reading that left out content words (issue 13)."""

from __future__ import annotations

import pytest

from pipeline.kb import KnowledgeBase
from pipeline.planning import resolve_target
from pipeline.planning.errors import TargetResolutionError


@pytest.mark.parametrize("text, words", [
    ("the food which is not below a box", "'not'"),
    ("the beverage to the right of a food", "'beverage'"),
    ("the leftmost drink", "'leftmost'"),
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
