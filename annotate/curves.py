"""Learning curves: how much data a parser needs, from the minimal or the full seed.

:func:`learning_curve` trains a parser (:func:`pipeline.language.train`) on the first
``n`` examples of a seeded shuffle of the training part, for every ``n`` of ``sizes``
(nested subsets), from each starting parser, and measures on the held-out part
(:class:`CurvePoint`):

- **exact match**: canonical LF equality of the best parse;
- **grounding of the partly right readings**: among the held-out examples whose best
  parse is *not* an exact match, the share whose grounding is nevertheless the gold one
  (where grounding adds evidence beyond exact match);
- **Table 5's precision and recall** (:func:`annotate.tables_grounding.grounding_counts`:
  a description is grounded when its best reading is complete);
- **pair precision and recall**: over (description, object) pairs, the objects the best
  parse grounds to against the gold objects;
- the perceptron's **mistakes per epoch** and the entries GENLEX induced.

The minimal seed (:func:`minimal_parser`, ``pipeline/language/lexicon/minimal.ccg``) has
the nouns and determiners only; the full seed is the default parser.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

from annotate.dataset import Example
from annotate.errors import AnnotateError
from annotate.evaluation import sentence_lfs
from annotate.tables_grounding import grounding_counts
from pipeline.errors import PipelineError
from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase
from pipeline.language import (
    Lexicon,
    SemanticParser,
    SentenceTooLongError,
    TrainConfig,
    canonical,
    parse_lf,
    train,
)

__all__ = [
    "DEFAULT_SIZES",
    "CurvePoint",
    "PointEvaluation",
    "curve_examples",
    "curves_on_dataset",
    "evaluate_point",
    "inline_kb",
    "learning_curve",
    "minimal_lexicon",
    "minimal_parser",
]

DEFAULT_SIZES: tuple[int, ...] = (10, 30, 100, 300, 1000)
"""Training-set sizes of the curve (examples)."""

KBLookup = Callable[[Example], KnowledgeBase]


def minimal_lexicon() -> Lexicon:
    """The minimal seed lexicon (``pipeline/language/lexicon/minimal.ccg``)."""
    text = resources.files("pipeline.language").joinpath("lexicon/minimal.ccg").read_text(
        encoding="utf-8")
    return Lexicon.loads(text, source="seed", name="minimal.ccg")


def minimal_parser() -> SemanticParser:
    """A parser over :func:`minimal_lexicon` with the default weights."""
    return SemanticParser(minimal_lexicon())


def curve_examples(scenes: int, seed: int = 0, min_objects: int = 6,
                   max_objects: int = 12) -> list[Example]:
    """WEG-style examples of ``scenes`` simulated scenes (KBs inline, no split yet)."""
    from annotate.generate import GeneratorConfig, generate_examples
    from replay.scenes import simulated_kbs

    kbs = simulated_kbs(scenes, seed, min_objects, max_objects)
    return list(generate_examples(kbs, seed, GeneratorConfig(holdout=None)))


def inline_kb(example: Example) -> KnowledgeBase:
    """The example's inline KB (:class:`AnnotateError` without one)."""
    if example.kb is None:
        raise AnnotateError(f"example {example.id!r}: no knowledge base inline")
    return example.kb


@dataclass(frozen=True, slots=True)
class PointEvaluation:
    """A parser's measures on held-out examples (see the module docstring)."""

    n: int
    exact: int
    partial: int  # held-out examples whose best parse is not an exact match
    partial_grounded: int  # of those, grounded to the gold set all the same
    grounded: int  # all held-out examples grounded to the gold set
    table5_tp: int
    table5_fp: int
    pair_tp: int
    pair_fp: int
    pair_fn: int
    by_family: tuple[tuple[str, int, int], ...] = ()  # (family, exact, n)

    @property
    def exact_match(self) -> float:
        return self.exact / self.n if self.n else 0.0

    def to_json_dict(self) -> dict[str, Any]:
        def rate(a: int, b: int) -> float | None:
            return round(a / b, 4) if b else None

        return {"n": self.n, "exact_match": rate(self.exact, self.n),
                "grounding_accuracy": rate(self.grounded, self.n),
                "partial": self.partial,
                "partial_grounding_accuracy": rate(self.partial_grounded, self.partial),
                "table5_precision": rate(self.table5_tp, self.table5_tp + self.table5_fp),
                "table5_recall": rate(self.table5_tp, self.n),
                "pair_precision": rate(self.pair_tp, self.pair_tp + self.pair_fp),
                "pair_recall": rate(self.pair_tp, self.pair_tp + self.pair_fn),
                "exact_by_family": {f: [c, m] for f, c, m in self.by_family}}


def evaluate_point(parser: SemanticParser, examples: Sequence[Example],
                   kb_of: KBLookup) -> PointEvaluation:
    """Exact match, grounding and pair counts of ``parser`` on ``examples``."""
    grounders: dict[int, Grounder] = {}
    exact = partial = partial_ok = grounded = 0
    ptp = pfp = pfn = 0
    fams: dict[str, list[int]] = {}
    for ex in examples:
        kb = kb_of(ex)
        grounder = grounders.setdefault(id(kb), Grounder(kb))
        gold = set(ex.grounding)
        try:
            parses = parser.parse(ex.sentence, k=1)
        except SentenceTooLongError:
            parses = []
        ids: set[int] = set()
        if parses:
            try:
                ids = set(grounder.ground(parses[0].lf))
            except PipelineError:
                ids = set()
        is_exact = bool(parses) and parses[0].lf == canonical(parse_lf(ex.lf))
        ok = bool(parses) and ids == gold
        exact += is_exact
        grounded += ok
        slot = fams.setdefault(ex.family or "-", [0, 0])
        slot[0] += is_exact
        slot[1] += 1
        if not is_exact:
            partial += 1
            partial_ok += ok
        ptp += len(ids & gold)
        pfp += len(ids - gold)
        pfn += len(gold - ids)
    counts = grounding_counts(parser, examples, kb_of)
    return PointEvaluation(len(examples), exact, partial, partial_ok, grounded,
                           counts.tp, counts.fp, ptp, pfp, pfn,
                           tuple((f, c, m) for f, (c, m) in sorted(fams.items())))


@dataclass(frozen=True, slots=True)
class CurvePoint:
    """One training run of the curve: the seed it started from, the training size, the
    held-out measures, the perceptron's ``(epoch, mistakes, n)`` and the number of
    induced entries."""

    seed: str
    size: int
    evaluation: PointEvaluation
    epochs: tuple[tuple[int, int, int], ...]
    induced: int

    def to_json_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "train_examples": self.size,
                **self.evaluation.to_json_dict(),
                "mistakes_per_epoch": [m for e, m, _ in self.epochs if e > 0],
                "genlex_underivable": next((m for e, m, _ in self.epochs if e == 0), None),
                "induced_entries": self.induced}


def _recorder(out: list[tuple[int, int, int]]) -> Callable[[int, int, int], None]:
    def record(epoch: int, mistakes: int, n: int) -> None:
        out.append((epoch, mistakes, n))

    return record


def learning_curve(train_part: Sequence[Example], test_part: Sequence[Example],
                   bases: Mapping[str, SemanticParser], kb_of: KBLookup,
                   sizes: Sequence[int] = DEFAULT_SIZES, config: TrainConfig | None = None,
                   order_seed: int = 0,
                   progress: Callable[[str, int], None] | None = None) -> list[CurvePoint]:
    """One :class:`CurvePoint` per starting parser of ``bases`` and size of ``sizes``
    (sizes beyond the training part are left out); deterministic in the arguments.
    ``progress(seed_name, size)`` is called before each run."""
    if not train_part or not test_part:
        raise AnnotateError(f"a learning curve needs training and held-out examples, got "
                            f"{len(train_part)} and {len(test_part)}")
    cfg = config or TrainConfig()
    order = list(train_part)
    random.Random(order_seed).shuffle(order)
    points: list[CurvePoint] = []
    for name, base in bases.items():
        for size in sizes:
            if size > len(order):
                continue
            if progress is not None:
                progress(name, size)
            mistakes: list[tuple[int, int, int]] = []
            report = train(sentence_lfs(order[:size]), base, cfg,
                           progress=_recorder(mistakes))
            points.append(CurvePoint(name, size, evaluate_point(report.parser, test_part,
                                                                 kb_of),
                                     tuple(mistakes), len(report.induced)))
    return points


def curves_on_dataset(examples: Sequence[Example], kb_of: KBLookup,
                      bases: Mapping[str, SemanticParser], sizes: Sequence[int] = DEFAULT_SIZES,
                      held_out: Sequence[str] = (), test_fraction: float = 0.3, seed: int = 0,
                      config: TrainConfig | None = None, max_test: int = 0,
                      progress: Callable[[str, int], None] | None = None,
                      keep_split: Callable[[list[Example], Any], None] | None = None,
                      ) -> tuple[Any, list[CurvePoint]]:
    """Split ``examples`` honestly (:func:`annotate.splits.make_split` against the
    smallest vocabulary of ``bases``: a family unseen by it is unseen by all) and run
    :func:`learning_curve`; ``max_test`` > 0 evaluates on a seeded sample of that many
    held-out examples; ``keep_split(examples, manifest)`` receives the split before the
    training (e.g. :func:`annotate.splits.write_split`). Returns the split's manifest
    and the points."""
    from annotate.splits import make_split

    if not bases:
        raise AnnotateError("a learning curve needs at least one starting parser")
    smallest = min(bases.values(), key=lambda p: len(p.lexicon)).lexicon
    split, manifest = make_split(examples, smallest, test_fraction=test_fraction,
                                 held_out=held_out, seed=seed)
    if keep_split is not None:
        keep_split(split, manifest)
    train_part = [e for e in split if e.split == "train"]
    test_part = [e for e in split if e.split == "test"]
    if max_test and len(test_part) > max_test:
        test_part = random.Random(seed).sample(test_part, max_test)
    cfg = config or TrainConfig(seed=seed)
    return manifest, learning_curve(train_part, test_part, bases, kb_of, sizes, cfg,
                                    order_seed=seed, progress=progress)
