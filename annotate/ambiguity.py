"""Attachment ambiguity, where the parser's weights must decide (issue 14).

:func:`ambiguous_examples` writes, for scenes' KBs, sentences with two readings that
differ in grounding:

- **PP attachment** (kind ``pp``): "the drink to the left of the food on the box": the
  second phrase modifies the food (low) or the drink (high);
- **relative-clause attachment** (kind ``rc``): "the snack in front of the drink that is
  left of the food": the clause modifies the drink (low) or the snack (high).

The gold reading is the low attachment (the nearest noun: late closure, the usual
reading of English), written from a nested description of the generator
(:class:`annotate.generate.Description`); the example's gold grounding is that
description's denotation, and a sentence is kept only if the high reading denotes
another set (so the choice matters for the robot) and the low one is not empty. Every
example carries both readings' LFs (tags ``reading=low``, ``attachment=pp|rc``).

:func:`attachment_accuracy` scores a parser: an example counts ``1/t`` when the gold LF
is among the ``t`` distinct readings of best score (a tie is a coin toss: weights that do
not decide get no credit for the chart's order), 0 otherwise; :func:`uniform_parser`
is a parser all of whose feature weights are 0 except the penalties for skipping words
(a reading that ignores words is no reading), and :func:`learn_attachment` learns the
weights from training examples with the perceptron (no lexical induction), reporting
its mistakes per epoch.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from annotate.dataset import Example
from annotate.errors import AnnotateError
from annotate.generate import Constraint, Description, Noun, denotation, description_lf
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import (
    SemanticParser,
    SentenceLF,
    TrainConfig,
    canonical,
    format_lf,
    parse_lf,
    train,
)
from pipeline.language.parser import DEFAULT_WEIGHTS

__all__ = [
    "ATTACHMENT_PHRASES",
    "AttachmentResult",
    "ambiguous_examples",
    "attachment_accuracy",
    "learn_attachment",
    "uniform_parser",
]

ATTACHMENT_PHRASES: dict[Relation, str] = {
    Relation.LEFT: "to the left of", Relation.RIGHT: "to the right of",
    Relation.FRONT: "in front of", Relation.BEHIND: "behind",
    Relation.ABOVE: "on", Relation.BELOW: "under"}
"""The relation phrases of the ambiguous sentences (one each: the ambiguity is the point)."""

_KINDS = ("pp", "rc")
_ATTEMPTS = 200  # random draws of (noun, relation, noun, relation, noun) per example


def _np(noun: Noun) -> str:
    return f"the {noun.text}"


def ambiguous_examples(scenes: Iterable[tuple[str, KnowledgeBase]], seed: int = 0,
                       per_scene: int = 6) -> list[Example]:
    """At most ``per_scene`` ambiguous examples per scene, half of each kind where
    possible; deterministic in ``(scenes, seed, per_scene)``."""
    out: list[Example] = []
    for scene_id, kb in scenes:
        rng = random.Random(f"kejia.ambiguity/{seed}/{scene_id}")
        nouns = [Noun(c) for c in sorted(kb.categories)]
        nouns += [Noun(n, True) for n in sorted({o.name for o in kb.objects})]
        ext = {n: denotation(Description(n), kb) for n in nouns}
        pairs = {r: kb.pairs(r) for r in Relation}
        rels = list(Relation)
        made = 0
        seen: set[tuple[object, ...]] = set()
        for _attempt in range(_ATTEMPTS * per_scene):
            if made >= per_scene or len(nouns) < 3:
                break
            head, mid, last = rng.sample(nouns, 3)
            r1, r2 = rng.choice(rels), rng.choice(rels)
            if (head, r1, mid, r2, last) in seen:
                continue
            seen.add((head, r1, mid, r2, last))
            mids = {x for x, y in pairs[r2] if y in ext[last]} & ext[mid]
            low_set = {x for x, y in pairs[r1] if y in mids} & ext[head]
            high_set = ({x for x, y in pairs[r1] if y in ext[mid]}
                        & {x for x, y in pairs[r2] if y in ext[last]} & ext[head])
            if not low_set or low_set == high_set:
                continue
            nested = Description(head, (Constraint(r1, Description(mid, (
                Constraint(r2, Description(last)),))),))
            gold = denotation(nested, kb)
            if gold != low_set:
                raise AnnotateError(f"scene {scene_id!r}: two computations of the low "
                                    f"reading's set disagree ({sorted(gold)} and "
                                    f"{sorted(low_set)})")
            kind = _KINDS[made % 2]
            link = " that is " if kind == "rc" else " "
            text = (f"{_np(head)} {ATTACHMENT_PHRASES[r1]} {_np(mid)}{link}"
                    f"{ATTACHMENT_PHRASES[r2]} {_np(last)}")
            out.append(Example.create(
                id=f"{scene_id}-amb{made:03d}", scene_id=scene_id, sentence=text,
                lf=format_lf(description_lf(nested)), grounding=gold, kb=kb,
                annotator="generator:kejia.ambiguity/1", family=f"attach-{kind}",
                tags=(f"attachment={kind}", "reading=low")))
            made += 1
    return out


def uniform_parser(parser: SemanticParser) -> SemanticParser:
    """``parser`` with every feature weight 0 but the penalties for skipping words."""
    weights = {f: 0.0 for f in DEFAULT_WEIGHTS if not f.startswith("skip")}
    weights.update({f: 0.0 for f in parser.weights if not f.startswith("skip")})
    return parser.with_weights(weights)


@dataclass(frozen=True, slots=True)
class AttachmentResult:
    n: int
    exact: float  # sum of per-example credit (1/t for a t-way tie at the top)
    grounded: float  # the same for grounding to the gold set
    ties: int  # examples whose best score is shared by distinct readings

    @property
    def accuracy(self) -> float:
        return self.exact / self.n if self.n else 0.0

    @property
    def grounding_accuracy(self) -> float:
        return self.grounded / self.n if self.n else 0.0

    def to_json_dict(self) -> dict[str, object]:
        return {"n": self.n, "accuracy": round(self.accuracy, 4),
                "grounding_accuracy": round(self.grounding_accuracy, 4), "ties": self.ties}


def attachment_accuracy(parser: SemanticParser, examples: Sequence[Example],
                        k: int = 8) -> AttachmentResult:
    """Credit of ``parser``'s best readings on ``examples`` (see the module docstring)."""
    from pipeline.grounding import Grounder

    exact = grounded = 0.0
    ties = 0
    for ex in examples:
        parses = [p for p in parser.parse(ex.sentence, k=k) if not p.skipped]
        if not parses:
            continue
        best = max(p.score for p in parses)
        top: dict[str, object] = {}
        for p in parses:
            if abs(p.score - best) <= 1e-9:
                top.setdefault(format_lf(p.lf), p.lf)
        ties += len(top) > 1
        gold = format_lf(canonical(parse_lf(ex.lf)))
        exact += (gold in top) / len(top)
        assert ex.kb is not None
        g = Grounder(ex.kb)
        grounded += sum(sorted(g.ground(lf)) == list(ex.grounding)  # type: ignore[arg-type]
                        for lf in top.values()) / len(top)
    return AttachmentResult(len(examples), exact, grounded, ties)


def learn_attachment(parser: SemanticParser, examples: Sequence[Example], epochs: int = 5,
                     seed: int = 0) -> tuple[SemanticParser, tuple[tuple[int, int, int], ...]]:
    """Perceptron weights (no lexical induction) from ``parser``; the trained parser and
    its ``(epoch, mistakes, n)``."""
    report = train([SentenceLF.of(e.sentence, e.lf, e.family) for e in examples], parser,
                   TrainConfig(epochs=epochs, seed=seed, genlex=False, prune=False))
    return report.parser, report.epochs
