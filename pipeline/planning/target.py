"""From what the user names to the object to plan for: an id, or a sentence to ground.

:func:`resolve_target` returns a :class:`TargetResolution`: the one object the text
denotes, or why there is none (nothing parses, nothing matches, several match: the
candidates, so that a caller can ask back). It raises nothing for such outcomes;
:meth:`TargetResolution.require` turns them into a :class:`TargetResolutionError`.

>>> resolve_target("the food to the left of a drink", kb).target    # doctest: +SKIP
3
>>> resolve_target("I want food", kb).candidates                     # doctest: +SKIP
(3, 8)
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pipeline.kb import KnowledgeBase
from pipeline.planning.errors import TargetResolutionError, UnknownTargetError

if TYPE_CHECKING:
    from pipeline.language import SemanticParser

__all__ = ["TargetResolution", "resolve_target"]

_ID = re.compile(r"[+-]?\d{1,100}")


@dataclass(frozen=True, slots=True)
class TargetResolution:
    """What ``text`` denotes in a knowledge base.

    ``target`` is the one object (``None`` when there is not exactly one); ``candidates``
    the objects the sentence denotes, ascending (empty for an id, or when nothing
    matches); ``lf`` the logical form of the best parse (``None`` for an id or when nothing
    parses); ``reason`` why there is no target (``None`` when there is one).
    """

    text: str
    target: int | None
    candidates: tuple[int, ...] = ()
    lf: str | None = None
    reason: str | None = None

    @property
    def is_id(self) -> bool:
        """The text was an object id, not a sentence."""
        return self.lf is None and bool(_ID.fullmatch(self.text.strip()))

    def require(self) -> int:
        """The target, or :class:`TargetResolutionError` with :attr:`reason` and the
        candidates."""
        if self.target is None:
            raise TargetResolutionError(self.reason or f"no target for {self.text!r}",
                                        self.candidates)
        return self.target

    def to_json_dict(self) -> dict[str, Any]:
        """``text``, ``lf`` and ``candidates`` (the ``query`` field of ``kejia plan --json``)."""
        return {"text": self.text, "lf": self.lf, "candidates": list(self.candidates)}


def resolve_target(text: str, kb: KnowledgeBase,
                   parser: SemanticParser | None = None) -> TargetResolution:
    """The object ``text`` names in ``kb``: an id (``"3"``), or a description (``"the food
    to the left of a drink"``) parsed with ``parser`` (default: the seed-lexicon parser)
    and grounded in ``kb``; its best parse must be complete (skip no content word) and
    denote exactly one object."""
    raw = text.strip()
    if _ID.fullmatch(raw):
        oid = int(raw)
        if oid in kb.ids:
            return TargetResolution(text, oid)
        return TargetResolution(text, None, reason=str(UnknownTargetError(oid, kb.ids)))
    from pipeline.grounding import Grounder
    from pipeline.language import SemanticParser

    parses = (parser or SemanticParser.default()).parse(text)
    if not parses:
        return TargetResolution(
            text, None, reason=f"could not parse the target description {text!r}; give an "
                               "object id or a phrase such as 'the food to the left of a drink'")
    best = parses[0]
    if not best.complete:
        words = ", ".join(repr(w) for w in best.skipped_content)
        return TargetResolution(
            text, None, (), best.lf_text,
            f"did not understand {words} in {text!r} (the reading {best.lf_text} leaves "
            f"{'them' if len(best.skipped_content) > 1 else 'it'} out); not planning for a "
            "partial reading: rephrase, or give an object id")
    result = Grounder(kb).evaluate(best.lf)
    ids = tuple(sorted(result.ids))
    if len(ids) == 1 and not result.decided:
        # the only candidate, but the KB cannot tell that it is what was meant ("the can
        # next to the water" on a KB without positions): ask, never plan on a guess
        notes = "; ".join(result.notes) or "the knowledge base cannot decide it"
        return TargetResolution(
            text, None, ids, best.lf_text,
            f"{text!r} may mean {ids[0]} ({kb.object(ids[0]).name}), but {notes}; not "
            "planning on a guess: give its id or a more precise description")
    if len(ids) == 1:
        return TargetResolution(text, ids[0], ids, best.lf_text)
    if not ids:
        why = f"no object matches {text!r} (logical form {best.lf_text}) in the knowledge base"
    else:
        listed = ", ".join(f"{i} ({kb.object(i).name})" for i in ids)
        why = (f"{text!r} matches {len(ids)} objects: {listed}; say which one "
               "(e.g. give its id or a more precise description)")
    return TargetResolution(text, None, ids, best.lf_text, why)
