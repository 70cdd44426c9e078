"""The parser's proposal for a description, and the check of a logical form as typed.

:func:`propose` parses a sentence with the semantic parser (the KB's object names and
categories added as nouns, as ``kejia ground`` does) and grounds its best reading in the
scene's KB. :func:`check_lf` validates a logical form an annotator typed: it must parse
(the ASCII syntax of ``docs/language.md``), have no free variable, be of type ``<e,t>``
(a description of objects), apply the relation predicates (``left_rel`` ...) to two
arguments and every other predicate to one; a predicate that names nothing of the scene
is a warning, not an error. Both return the grounding (the ids the LF denotes).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any

from annotate.errors import AnnotateError
from pipeline.errors import PipelineError
from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import (
    FnType,
    format_lf,
    free_vars,
    parse_lf,
    predicate_name,
    predicates,
    type_of,
)

__all__ = [
    "MAX_LF_CHARS",
    "MAX_SENTENCE_CHARS",
    "LFCheck",
    "LFCheckError",
    "Proposal",
    "check_lf",
    "propose",
]

MAX_SENTENCE_CHARS = 500
"""The longest description accepted (characters)."""
MAX_LF_CHARS = 2000
"""The longest logical form accepted (characters)."""

_DESCRIPTION = FnType("e", "t")
_RELATIONS = frozenset(r.predicate for r in Relation)
_EVERYTHING = frozenset({"object", "thing", "objects", "things", "item", "entity"})


class LFCheckError(AnnotateError):
    """A logical form that is not a valid description; the message says why."""


@dataclass(frozen=True, slots=True)
class LFCheck:
    """A valid logical form: its text as the project writes it, its grounding in the
    scene's KB (sorted ids) and warnings (predicates the scene does not know)."""

    lf: str
    grounding: tuple[int, ...]
    warnings: tuple[str, ...] = ()

    def to_json_dict(self) -> dict[str, Any]:
        return {"lf": self.lf, "grounding": list(self.grounding),
                "warnings": list(self.warnings)}


@dataclass(frozen=True, slots=True)
class Proposal:
    """The parser's reading of a sentence: ``lf`` ``None`` when there is none (``reason``
    says why); ``complete`` is false when the reading skipped content words."""

    lf: str | None
    grounding: tuple[int, ...] = ()
    complete: bool = False
    skipped_content: tuple[str, ...] = ()
    act: str | None = None
    reason: str = ""
    warnings: tuple[str, ...] = field(default=())

    def to_json_dict(self) -> dict[str, Any]:
        return {"lf": self.lf, "grounding": list(self.grounding), "complete": self.complete,
                "skipped_content": list(self.skipped_content), "act": self.act,
                "reason": self.reason, "warnings": list(self.warnings)}


def _known_predicates(kb: KnowledgeBase) -> set[str]:
    known = set(_EVERYTHING) | set(_RELATIONS)
    for obj in kb.objects:
        for text in (obj.name, *obj.categories):
            known.add(text)
            with contextlib.suppress(PipelineError):
                known.add(predicate_name(text))
    return known


def check_lf(text: str, kb: KnowledgeBase) -> LFCheck:
    """Validate the logical form ``text`` as a description of objects of ``kb``."""
    if not isinstance(text, str) or not text.strip():
        raise LFCheckError("the logical form is empty")
    if len(text) > MAX_LF_CHARS:
        raise LFCheckError(f"the logical form has {len(text)} characters; at most "
                           f"{MAX_LF_CHARS} are accepted")
    try:
        term = parse_lf(text)
    except PipelineError as err:
        raise LFCheckError(f"not a logical form: {err}") from err
    free = sorted(free_vars(term))
    if free:
        raise LFCheckError(f"free variable{'s' if len(free) > 1 else ''} {', '.join(free)}: "
                           f"bind {'them' if len(free) > 1 else 'it'} (exists y.) or quote "
                           f"object names (\"ice tea\")")
    try:
        kind = type_of(term)
    except PipelineError as err:
        raise LFCheckError(f"ill-typed: {err}") from err
    if kind != _DESCRIPTION:
        raise LFCheckError(f"a description of objects has type <e,t> (lambda x. ...), this "
                           f"one has type {kind}")
    warnings: list[str] = []
    known = _known_predicates(kb)
    for pred in predicates(term):
        want = 2 if pred.name in _RELATIONS else 1
        if len(pred.args) != want:
            raise LFCheckError(f"predicate {pred.name} takes {want} argument"
                               f"{'s' if want > 1 else ''}, got {len(pred.args)}")
        if pred.name not in known and pred.name not in {w.split(":")[0] for w in warnings}:
            warnings.append(f"{pred.name}: no object of this scene has that name or category")
    try:
        ids = Grounder(kb).ground(term)
    except PipelineError as err:
        raise LFCheckError(f"cannot ground it: {err}") from err
    return LFCheck(format_lf(term), tuple(sorted(ids)), tuple(warnings))


def propose(parser: Any, sentence: str, kb: KnowledgeBase) -> Proposal:
    """The parser's best reading of ``sentence`` in ``kb`` and its grounding.

    ``parser`` is a :class:`pipeline.language.SemanticParser`; a sentence it cannot read
    (no reading, too long) gives a proposal without ``lf`` and the reason.
    """
    if not isinstance(sentence, str) or not sentence.strip():
        raise LFCheckError("the description is empty")
    if len(sentence) > MAX_SENTENCE_CHARS:
        raise LFCheckError(f"the description has {len(sentence)} characters; at most "
                           f"{MAX_SENTENCE_CHARS} are accepted")
    names = [o.name for o in kb.objects] + sorted(kb.categories)
    try:
        parses = parser.with_names(names).parse(sentence, k=1)
    except PipelineError as err:
        return Proposal(None, reason=str(err))
    if not parses:
        return Proposal(None, reason="no reading spans the sentence")
    best = parses[0]
    try:
        checked = check_lf(best.lf_text, kb)
    except LFCheckError as err:
        return Proposal(best.lf_text, (), best.complete, tuple(best.skipped_content),
                        best.act.value, reason=str(err))
    return Proposal(checked.lf, checked.grounding, best.complete,
                    tuple(best.skipped_content), best.act.value, warnings=checked.warnings)
