"""Merging annotators' description files."""

from __future__ import annotations

import pytest

from annotate.dataset import Example
from annotate.dataset_v2 import Status
from annotate.merge import MergeError, merge_descriptions


def _d(id: str, lf: str = "lambda x. drink(x)", time: str | None = None,
       status: Status = Status.CONFIRMED) -> Example:
    return Example(id=id, scene_id="s", sentence="the drinks", lf=lf, grounding=(),
                   annotator="human:a", status=status, time=time)


def test_duplicates_conflicts_and_latest() -> None:
    a = [_d("1"), _d("2", time="2026-12-16T09:00:00Z")]
    b = [_d("1"), _d("2", lf="lambda x. can(x)", time="2026-12-16T10:00:00Z"),
         _d("3", status=Status.PROPOSED)]
    with pytest.raises(MergeError, match="'2' differs between A and B"):
        merge_descriptions([("A", a), ("B", b)])
    r = merge_descriptions([("A", a), ("B", b)], on_conflict="latest")
    assert [e.id for e in r.examples] == ["1", "2", "3"]
    assert r.examples[1].lf == "lambda x. can(x)"
    assert (r.duplicates, r.replaced) == (1, 1)
    r2 = merge_descriptions([("B", b), ("A", a)], on_conflict="latest")
    assert r2.examples[1].lf == "lambda x. can(x)"  # later wins whatever the order
    only = merge_descriptions([("A", a), ("B", b)], on_conflict="latest", confirmed_only=True)
    assert [e.id for e in only.examples] == ["1", "2"] and only.filtered == 1
    with pytest.raises(MergeError, match="same time"):
        merge_descriptions([("A", [_d("9", time="2026-12-16T09:00:00Z")]),
                            ("B", [_d("9", lf="lambda x. can(x)",
                                      time="2026-12-16T09:00:00Z")])], on_conflict="latest")
