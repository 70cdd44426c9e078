"""Answers beyond picking one object: counting, yes/no questions, several referents, and
sets the KB cannot decide.

- "How many drinks are behind the can?" (:attr:`UserAct.COUNT`) is answered with the
  number ("There are two drinks behind a can on the table."); the counted objects become
  the open candidates, so the user can go on ("I want the one left of ...").
- "Is there a food under a box?" (:attr:`UserAct.YESNO`) is answered yes or no; a yes
  names a single object and asks "Do you want it?", or asks which one of several.
- A plural request ("bring me all the drinks behind the can", :attr:`Parse.plural`)
  confirms every object and emits one :class:`~pipeline.dialogue.manager.FetchGoal` per
  object, to be fetched in turn (the planner takes one target at a time).
- When the KB cannot decide the set (``Grounding.certain`` smaller than ``ids``: "the
  leftmost drink" where the relations do not order two drinks, "next to" on a KB without
  positions), the robot says why and asks which of the possible objects is meant; it
  never fetches an undecided object without the user's say.

:func:`Resolved` carries a grounding with what is certain; :func:`answer_question` and
:func:`undecided_text` render the replies with :class:`ReplyTemplates`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pipeline.dialogue.replies import Phrase, ReplyTemplates, describe, number_word
from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase
from pipeline.language import Term, UserAct

__all__ = ["Resolved", "answer_question", "names_text", "undecided_text"]


@dataclass(frozen=True, slots=True)
class Resolved:
    """The objects a sentence may denote (``ids``), those it certainly denotes and why
    they differ (``notes``: sentences of :class:`pipeline.grounding.Grounding`)."""

    ids: frozenset[int]
    certain: frozenset[int]
    notes: tuple[str, ...] = ()

    @property
    def decided(self) -> bool:
        return self.ids == self.certain

    def within(self, candidates: frozenset[int]) -> Resolved:
        """The same restricted to ``candidates`` (narrowing an open set)."""
        return Resolved(self.ids & candidates, self.certain & candidates, self.notes)


def _name(kb: KnowledgeBase, object_id: int) -> str:
    try:
        return kb.object(object_id).name
    except PipelineError:
        return str(object_id)


def names_text(kb: KnowledgeBase, ids: Sequence[int], joiner: str = "and") -> str:
    """``"the porridge and the mushroom sauce"`` (ids in the order given)."""
    names = [f"the {_name(kb, i)}" for i in ids]
    if len(names) <= 1:
        return names[0] if names else ""
    return ", ".join(names[:-1]) + f" {joiner} {names[-1]}"


def _notes(r: Resolved) -> str:
    return "; ".join(r.notes) if r.notes else "what I know does not decide it"


def undecided_text(t: ReplyTemplates, r: Resolved, kb: KnowledgeBase) -> str:
    """The reply to an undecided set: why, and which objects it could be."""
    ids = sorted(r.ids)
    if len(ids) == 1:
        return t.render("undecided_one", notes=_notes(r), name=_name(kb, ids[0]))
    return t.render("undecided", notes=_notes(r), names=names_text(kb, ids, "or"))


def answer_question(t: ReplyTemplates, act: UserAct, lf: Term, r: Resolved,
                    kb: KnowledgeBase) -> tuple[str, str]:
    """``(robot act, text)`` answering a counting or yes/no question about ``r``.

    The robot act is ``"answer"`` (a count, a single object asked about, or no), ``"ask"``
    (yes, several: which one?) or ``"check"`` (undecided)."""
    phrase = describe(lf, kb) or Phrase("object")
    n = len(r.ids)
    if not r.decided:
        if act is UserAct.COUNT:
            return "check", t.render("count_undecided", notes=_notes(r),
                                     low=number_word(len(r.certain)), high=number_word(n),
                                     names=names_text(kb, sorted(r.ids), "or"))
        return "check", undecided_text(t, r, kb)
    if act is UserAct.COUNT:
        if n == 0:
            return "answer", t.render("count_none", bare=phrase.bare(),
                                      plural=phrase.plural_bare())
        return "answer", t.render("count_answer", be="is" if n == 1 else "are",
                                  count=phrase.counted(n))
    if n == 0:
        return "answer", t.render("yes_no_none", bare=phrase.bare())
    if n == 1:
        (only,) = r.ids
        return "answer", t.render("yes_one", count=phrase.counted(1), name=_name(kb, only))
    return "ask", t.render("yes_many", count=phrase.counted(n))
