"""Training a parser on a WEG dataset and evaluating it: exact match and grounding accuracy.

:func:`train_on_dataset` holds out the examples of split ``test`` (and of any template
family asked for), trains on the rest (:func:`pipeline.language.train`) and reports, in a
:class:`TrainingSummary`, the exact-match accuracy (canonical LF equality) of the
starting parser and of the trained one on the held-out examples, per template family,
and the grounding accuracy of the trained parser: the share of held-out examples whose
best parse grounds, in the example's knowledge base, to exactly the gold grounding.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from annotate.dataset import Example
from annotate.errors import AnnotateError
from pipeline.grounding import Grounder, GroundingError
from pipeline.kb import KnowledgeBase
from pipeline.language import (
    Evaluation,
    SemanticParser,
    SentenceLF,
    SentenceTooLongError,
    TrainConfig,
    evaluate,
    train,
)

__all__ = [
    "TrainingSummary",
    "grounding_accuracy",
    "held_out",
    "sentence_lfs",
    "train_on_dataset",
]

KBLookup = Callable[[Example], KnowledgeBase]
"""The knowledge base of an example (e.g. an :class:`annotate.dataset.KBResolver`)."""


def held_out(examples: Iterable[Example], test_families: Iterable[str] = ()
             ) -> tuple[list[Example], list[Example]]:
    """``(train, test)``: test holds split ``test`` and the families ``test_families``."""
    families = set(test_families)
    train_part: list[Example] = []
    test_part: list[Example] = []
    for ex in examples:
        held = ex.split == "test" or (ex.family is not None and ex.family in families)
        (test_part if held else train_part).append(ex)
    return train_part, test_part


def sentence_lfs(examples: Iterable[Example]) -> list[SentenceLF]:
    """The (sentence, gold LF, family) pairs that parser training and evaluation take."""
    return [SentenceLF.of(ex.sentence, ex.lf, ex.family) for ex in examples]


def grounding_accuracy(parser: SemanticParser, examples: Sequence[Example],
                       kb_of: KBLookup) -> float | None:
    """The share of ``examples`` whose best parse grounds to exactly the gold grounding.

    A sentence with no parse (or beyond the parser's bounds), or whose LF cannot be
    grounded, counts as wrong. ``None``
    when there are no examples or the KB of one of them cannot be found.
    """
    if not examples:
        return None
    grounders: dict[int, Grounder] = {}
    correct = 0
    for ex in examples:
        try:
            kb = kb_of(ex)
        except AnnotateError:
            return None
        grounder = grounders.setdefault(id(kb), Grounder(kb))
        try:
            parses = parser.parse(ex.sentence, k=1)
        except SentenceTooLongError:  # beyond the parser's bounds: counts as wrong
            continue
        if not parses:
            continue
        try:
            ids = grounder.ground(parses[0].lf)
        except GroundingError:
            continue
        correct += sorted(ids) == list(ex.grounding)
    return correct / len(examples)


@dataclass(frozen=True, slots=True)
class TrainingSummary:
    """What one training run learned and how well the result does (no timings: golden)."""

    train_examples: int
    test_examples: int
    induced: tuple[str, ...]
    epochs: tuple[tuple[int, int, int], ...]  # perceptron epochs: (epoch, mistakes, n)
    train_exact_match: Evaluation
    test_exact_match_base: Evaluation | None
    test_exact_match: Evaluation | None
    test_grounding_accuracy: float | None

    def to_json_dict(self) -> dict[str, Any]:
        """The report of ``kejia annotate train --json`` (``docs/language.md``)."""
        return {
            "train_examples": self.train_examples,
            "test_examples": self.test_examples,
            "induced_entries": list(self.induced),
            "epochs": [{"epoch": e, "mistakes": m, "n": n} for e, m, n in self.epochs],
            "train_exact_match": self.train_exact_match.to_json_dict(),
            "test_exact_match_base": (self.test_exact_match_base.to_json_dict()
                                      if self.test_exact_match_base else None),
            "test_exact_match": (self.test_exact_match.to_json_dict()
                                 if self.test_exact_match else None),
            "test_grounding_accuracy": self.test_grounding_accuracy,
        }


def train_on_dataset(examples: Sequence[Example], base: SemanticParser, kb_of: KBLookup,
                     config: TrainConfig | None = None, test_families: Iterable[str] = (),
                     progress: Callable[[int, int, int], None] | None = None,
                     source: str = "dataset") -> tuple[SemanticParser, TrainingSummary]:
    """Train on the examples not held out (see :func:`held_out`) and evaluate.

    Deterministic in its arguments. ``progress(epoch, mistakes, n)`` is passed on to
    :func:`pipeline.language.train`. Raises :class:`AnnotateError` (naming ``source``)
    when there is nothing to train on.
    """
    if not examples:
        raise AnnotateError(f"{source}: the dataset holds no examples")
    train_part, test_part = held_out(examples, test_families)
    if not train_part:
        raise AnnotateError(f"{source}: every example is held out; nothing to train on")
    train_pairs, test_pairs = sentence_lfs(train_part), sentence_lfs(test_part)
    report = train(train_pairs, base, config or TrainConfig(), progress=progress)
    trained = report.parser
    summary = TrainingSummary(
        train_examples=len(train_part),
        test_examples=len(test_part),
        induced=report.induced,
        epochs=report.epochs,
        train_exact_match=evaluate(trained, train_pairs),
        test_exact_match_base=evaluate(base, test_pairs) if test_pairs else None,
        test_exact_match=evaluate(trained, test_pairs) if test_pairs else None,
        test_grounding_accuracy=grounding_accuracy(trained, test_part, kb_of),
    )
    return trained, summary
