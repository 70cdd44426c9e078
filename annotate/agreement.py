"""Agreement between annotators who annotated the same sentences of the same scenes.

Two descriptions are *the same item* when they are of the same scene and their sentences
are equal up to case, spacing and final punctuation (an annotator annotating another's
sentence in the tool gives such a pair). Over the items two annotators share (their
confirmed descriptions only; an annotator's last one when a sentence occurs twice):

- **Cohen's kappa on groundings**: every object of the item's scene is one decision per
  annotator (in the grounding or not), pooled over all shared items:
  ``kappa = (p_o - p_e) / (1 - p_e)`` with ``p_o`` the observed agreement and ``p_e`` the
  agreement expected from each annotator's own rate of "in". When ``p_e = 1`` (both put
  every object in, or none) kappa is undefined (``None``);
- **exact match on logical forms**: the share of items whose two logical forms are equal
  up to the names of bound variables and the order of conjuncts
  (:func:`pipeline.language.lf_equal`).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from annotate.dataset import Example
from annotate.errors import AnnotateError
from pipeline.kb import KnowledgeBase
from pipeline.language import lf_equal, parse_lf

__all__ = ["Agreement", "AgreementError", "agreement", "pairwise_agreement", "same_item_key"]


class AgreementError(AnnotateError):
    """Agreement cannot be computed (e.g. a description without a KB)."""


@dataclass(frozen=True, slots=True)
class Agreement:
    """The agreement of annotators ``a`` and ``b`` (see the module docstring).

    ``scenes``: scenes both annotated (any sentence); ``items``: shared sentences;
    ``decisions``: object decisions pooled for kappa; ``kappa`` / ``lf_exact`` ``None``
    when there is nothing to compare (or kappa is undefined).
    """

    a: str
    b: str
    scenes: int
    items: int
    decisions: int
    observed: float | None
    expected: float | None
    kappa: float | None
    lf_exact: float | None

    def to_json_dict(self) -> dict[str, Any]:
        return {"a": self.a, "b": self.b, "scenes": self.scenes, "items": self.items,
                "decisions": self.decisions, "observed": self.observed,
                "expected": self.expected, "kappa": self.kappa, "lf_exact": self.lf_exact}


_SPACE = re.compile(r"\s+")


def same_item_key(ex: Example) -> tuple[str, str]:
    """(scene, sentence folded: case, runs of spaces and final ``.!?`` ignored)."""
    text = _SPACE.sub(" ", ex.sentence.casefold()).strip().rstrip(".!?").strip()
    return ex.scene_id, text


def _latest(items: Iterable[Example]) -> dict[tuple[str, str], Example]:
    out: dict[tuple[str, str], Example] = {}
    for ex in items:
        key = same_item_key(ex)
        old = out.get(key)
        if old is None or (ex.time or "") >= (old.time or ""):
            out[key] = ex
    return out


def agreement(a: Sequence[Example], b: Sequence[Example],
              kb_of: Callable[[Example], KnowledgeBase] | None = None,
              names: tuple[str, str] = ("a", "b")) -> Agreement:
    """The agreement of two annotators' descriptions ``a`` and ``b``; ``kb_of`` gives an
    example's KB (default: its inline ``kb``)."""
    ia = _latest(e for e in a if e.confirmed)
    ib = _latest(e for e in b if e.confirmed)
    scenes = len({e.scene_id for e in a} & {e.scene_id for e in b})
    shared = sorted(set(ia) & set(ib))
    agree = n = in_a = in_b = same_lf = 0
    for key in shared:
        ea, eb = ia[key], ib[key]
        kb = kb_of(ea) if kb_of is not None else ea.kb
        if kb is None:
            raise AgreementError(f"description {ea.id!r} has no inline KB: agreement needs "
                                 f"the objects of scene {ea.scene_id!r}")
        ga, gb = set(ea.grounding), set(eb.grounding)
        for oid in kb.ids:
            x, y = oid in ga, oid in gb
            n += 1
            agree += x == y
            in_a += x
            in_b += y
        same_lf += bool(ea.lf and eb.lf and lf_equal(parse_lf(ea.lf), parse_lf(eb.lf)))
    if n == 0:
        return Agreement(*names, scenes, len(shared), 0, None, None, None,
                         same_lf / len(shared) if shared else None)
    po = agree / n
    pa, pb = in_a / n, in_b / n
    pe = pa * pb + (1 - pa) * (1 - pb)
    kappa = None if pe >= 1.0 else (po - pe) / (1 - pe)
    return Agreement(*names, scenes, len(shared), n, po, pe, kappa, same_lf / len(shared))


def pairwise_agreement(examples: Iterable[Example],
                       kb_of: Callable[[Example], KnowledgeBase] | None = None
                       ) -> list[Agreement]:
    """:func:`agreement` of every pair of annotators in ``examples``, by name."""
    by: dict[str, list[Example]] = {}
    for ex in examples:
        by.setdefault(ex.annotator, []).append(ex)
    return [agreement(by[x], by[y], kb_of, (x, y))
            for x, y in itertools.combinations(sorted(by), 2)]
