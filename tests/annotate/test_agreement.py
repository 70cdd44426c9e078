"""Inter-annotator agreement: Cohen's kappa on groundings, exact match on logical forms."""

from __future__ import annotations

import pytest

from annotate.agreement import AgreementError, agreement, pairwise_agreement
from annotate.dataset import Example
from annotate.dataset_v2 import Status
from pipeline.kb import KnowledgeBase


def _d(who: str, n: int, sentence: str, lf: str, ids: tuple[int, ...], kb: KnowledgeBase,
       scene: str = "s1", status: Status = Status.CONFIRMED) -> Example:
    return Example(id=f"{scene}.{who}.{n}", scene_id=scene, sentence=sentence, lf=lf,
                   grounding=ids, kb=kb, annotator=f"human:{who}", status=status)


def test_kappa_by_hand(table1_kb: KnowledgeBase) -> None:
    drink = "lambda x. drink(x)"
    a = [_d("a", 1, "The drinks.", drink, (1, 2, 4, 6), table1_kb),
         _d("a", 2, "the can", "lambda x. can(x)", (3, 7, 8), table1_kb),
         _d("a", 3, "only mine", drink, (1,), table1_kb)]
    b = [_d("b", 1, "the  drinks", "lambda y. drink(y)", (1, 2, 4), table1_kb),
         _d("b", 2, "THE CAN", "lambda x. can(x) & food(x)", (3, 7, 8), table1_kb),
         _d("b", 3, "rejected", drink, (), table1_kb, status=Status.REJECTED)]
    r = agreement(a, b, names=("a", "b"))
    assert (r.scenes, r.items, r.decisions) == (1, 2, 16)
    # 16 decisions, one disagreement (object 6); a says "in" 7 times, b 6 times
    po, pa, pb = 15 / 16, 7 / 16, 6 / 16
    pe = pa * pb + (1 - pa) * (1 - pb)
    assert r.observed == pytest.approx(po) and r.expected == pytest.approx(pe)
    assert r.kappa == pytest.approx((po - pe) / (1 - pe))
    assert r.lf_exact == pytest.approx(0.5)  # alpha-variants match; the added conjunct not
    assert [(p.a, p.b) for p in pairwise_agreement(a + b)] == [("human:a", "human:b")]


def test_perfect_undefined_and_empty(table1_kb: KnowledgeBase) -> None:
    same = [_d("a", 1, "the drinks", "lambda x. drink(x)", (1, 2, 4, 6), table1_kb)]
    other = [_d("b", 1, "the drinks", "lambda x. drink(x)", (1, 2, 4, 6), table1_kb)]
    assert agreement(same, other).kappa == pytest.approx(1.0)
    none_a = [_d("a", 1, "nothing", "lambda x. spaceship(x)", (), table1_kb)]
    none_b = [_d("b", 1, "nothing", "lambda x. spaceship(x)", (), table1_kb)]
    r = agreement(none_a, none_b)
    assert r.kappa is None and r.observed == 1.0  # p_e = 1: kappa undefined
    disjoint = agreement(same, [_d("b", 1, "a can", "lambda x. can(x)", (3,), table1_kb)])
    assert disjoint.items == 0 and disjoint.kappa is None and disjoint.lf_exact is None
    bare = Example(id="x", scene_id="s1", sentence="the drinks", lf="lambda x. drink(x)",
                   grounding=(1,), annotator="human:b")
    with pytest.raises(AgreementError, match="no inline KB"):
        agreement([bare], same)
