"""The dialogue manager of the paper's Table 3: it keeps the candidate objects across turns.

A turn is a sentence; the parser gives its logical form and dialogue act, grounding gives
the objects it denotes, and :func:`step` (a pure function of the state, the parse and the
KB) gives the new state and the robot's reply:

- a *request* ("I want food") grounds to the candidates; several make the robot say how
  many there are and ask which one; exactly one confirms it and emits a
  :class:`FetchGoal` for the planner; none says so and keeps the previous state;
- a further constraint, an *inform* ("The food is below a box") or a request whose
  grounding overlaps the open candidates, intersects with them (narrowing); an inform
  that leaves nothing says so and keeps the state;
- a *query* ("Tell me what objects are on the table?") counts and asks, and its answer
  becomes the candidate set;
- a new request (one that does not overlap the candidates, or any request after a goal
  was confirmed) starts afresh;
- a reading that skipped a content word (:attr:`Parse.complete` false: "not",
  "beverage", "leftmost") is never grounded: for a word no entry knows the robot asks
  what it is ("I don't know 'beverage'. Is it a drink, a food or a snack?",
  :mod:`pipeline.dialogue.clarify`), learns the answer for the rest of the session and
  then acts on the sentence; for a construction it cannot use it asks to rephrase;
  the state is kept;
- skipped function words are named in the reply; when such a sentence leaves one
  candidate, the robot asks "Do you want the ...?" instead of fetching at once; a
  sentence with no parse at all, or one too long for the parser, is not understood and
  changes nothing;
- "yes" confirms a single open candidate (after "Do you want it?"); "no" drops it;
- "how many ...?" and "is there ...?" are answered with a number or yes/no
  (:mod:`pipeline.dialogue.questions`); a plural request ("all the drinks ...") confirms
  every object, one :class:`FetchGoal` each (:attr:`Reply.goals`), fetched in turn; a set
  the KB cannot decide ("the leftmost drink" when the relations do not order two drinks)
  is said to be undecided and asked about, never fetched unasked.

:class:`DialogueManager` wraps :func:`step` for a parser and a KB: ``.turn(text)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

from pipeline.dialogue.clarify import (
    LearnedWord,
    PendingWord,
    category_options,
    learned_word,
    or_list,
    with_example,
)
from pipeline.dialogue.questions import Resolved, answer_question, names_text, undecided_text
from pipeline.dialogue.replies import Phrase, ReplyTemplates, describe, quote_words
from pipeline.errors import PipelineError
from pipeline.grounding import Grounder, Grounding
from pipeline.kb import KnowledgeBase
from pipeline.language import (
    App,
    Lambda,
    Parse,
    SemanticParser,
    SentenceTooLongError,
    Term,
    UserAct,
    Var,
    beta_reduce,
    conj,
    tokenize,
    word_kind,
)

__all__ = [
    "Answer",
    "DialogueManager",
    "DialogueState",
    "FetchGoal",
    "GroundFn",
    "Reply",
    "RobotAct",
    "combine_queries",
    "step",
    "yes_no",
]

GroundFn = Callable[[Term], "frozenset[int] | Grounding"]
"""Grounding in one KB: a logical form to the ids it denotes (``Grounder(kb).ground``), or
to a :class:`~pipeline.grounding.Grounding` that also says what is certain
(``Grounder(kb).evaluate``, what :class:`DialogueManager` uses)."""


@dataclass(frozen=True, slots=True)
class FetchGoal:
    """The planner's task: fetch object ``object_id`` (the grounding ``G`` of Sect. 4)."""

    object_id: int


class Answer(StrEnum):
    """A sentence that only says yes or no (:func:`yes_no`), to a "Do you want ...?"."""

    YES = "yes"
    NO = "no"


class RobotAct(StrEnum):
    """What the robot's reply does."""

    ASK = "ask"  # several candidates: says how many, asks which one
    CONFIRM = "confirm"  # one candidate: confirms it and emits the fetch goal
    ANSWER = "answer"  # a query with exactly one answer: names it, asks "Do you want it?"
    CHECK = "check"  # one candidate from a partly understood sentence: asks to confirm
    NO_MATCH = "no_match"  # nothing matches: says so, keeps the state
    NOT_UNDERSTOOD = "not_understood"  # no parse: keeps the state
    CLARIFY = "clarify"  # an incomplete reading: asks about a word, or to rephrase


@dataclass(frozen=True, slots=True)
class DialogueState:
    """What the dialogue is about after ``turns`` turns.

    ``candidates`` is ``None`` when nothing is under discussion; ``query`` is the logical
    form that selects them (the request and its further constraints, conjoined); ``goal``
    is set once one object was confirmed (the next request then starts afresh);
    ``pending`` is the word the robot just asked about (the next turn may answer it).
    """

    candidates: frozenset[int] | None = None
    query: Term | None = None
    turns: int = 0
    goal: FetchGoal | None = None
    pending: PendingWord | None = None

    @property
    def is_open(self) -> bool:
        """Candidates are under discussion and none was confirmed yet."""
        return self.candidates is not None and self.goal is None


@dataclass(frozen=True, slots=True)
class Reply:
    """The robot's answer to one turn."""

    text: str
    act: RobotAct
    user_act: UserAct | None
    candidates: frozenset[int]
    goal: FetchGoal | None = None
    not_understood: tuple[str, ...] = ()
    lf_text: str | None = None
    turn: int = 0
    user_text: str = ""
    learned: LearnedWord | None = None
    goals: tuple[FetchGoal, ...] = ()

    def to_json_dict(self, kb: KnowledgeBase | None = None) -> dict[str, Any]:
        """The JSON form of ``kejia chat --json`` (``docs/dialogue.md``); with ``kb`` it
        also names the candidates and the goal."""
        ids = sorted(self.candidates)
        out: dict[str, Any] = {
            "turn": self.turn, "user": self.user_text, "reply": self.text,
            "act": self.act.value,
            "user_act": self.user_act.value if self.user_act is not None else None,
            "lf": self.lf_text,
            "candidates": ids,
        }
        if kb is not None:
            out["candidate_names"] = [_name(kb, i) for i in ids]
        goal: dict[str, Any] | None = None
        if self.goal is not None:
            goal = {"object_id": self.goal.object_id}
            if kb is not None:
                goal["name"] = _name(kb, self.goal.object_id)
        out["goal"] = goal
        out["goals"] = [g.object_id for g in self.goals]
        out["not_understood"] = list(self.not_understood)
        if self.learned is not None:
            out["learned"] = self.learned.to_json_dict()
        return out


def _name(kb: KnowledgeBase, object_id: int) -> str:
    try:
        return kb.object(object_id).name
    except PipelineError:
        return str(object_id)


def combine_queries(first: Term | None, second: Term) -> Term:
    """``lambda x. first(x) & second(x)``, beta-reduced (``first`` may be ``None``)."""
    if first is None:
        return second
    x = "x"
    return beta_reduce(Lambda(x, conj([App(first, Var(x)), App(second, Var(x))])))


# ---------------------------------------------------------------------- transition
def step(state: DialogueState, parse: Parse | None, kb: KnowledgeBase, ground: GroundFn,
         templates: ReplyTemplates | None = None, user_text: str = "",
         unknown_words: Sequence[str] = (), heard: bool = True,
         answer: Answer | None = None, open_words: Sequence[str] = ()
         ) -> tuple[DialogueState, Reply]:
    """The new state and the reply for one turn whose best parse is ``parse``.

    Pure: the result depends only on the arguments. ``ground`` maps an LF to the ids it
    denotes in ``kb`` (e.g. ``Grounder(kb).ground``). ``unknown_words`` are named in the
    reply when there is no parse (with a parse, its ``skipped`` words are). With ``heard``
    false (speech recognition was not confident) the robot asks to repeat and nothing
    changes. ``answer`` is :attr:`Answer.YES` or :attr:`Answer.NO` when the sentence is only
    that (see :func:`yes_no`); it is used before ``parse``. ``open_words`` are the skipped
    content words of ``parse`` that no lexical entry knows: an incomplete parse asks what
    the first of them is (else, with none, asks to rephrase).
    """
    t = templates or ReplyTemplates()
    turn = state.turns + 1
    kept = replace(state, turns=turn, pending=None)
    skipped = tuple(parse.skipped) if parse is not None else tuple(unknown_words)
    prefix = t.render("unknown_words", words=quote_words(skipped)) + " " if skipped else ""

    def reply(new_state: DialogueState, act: RobotAct, text: str,
              goals: tuple[FetchGoal, ...] | None = None) -> tuple[DialogueState, Reply]:
        goal = new_state.goal if act is RobotAct.CONFIRM else None
        if goals is None:
            goals = (goal,) if goal is not None else ()
        return new_state, Reply(prefix + text, act, parse.act if parse else None,
                                new_state.candidates or frozenset(), goal,
                                skipped, parse.lf_text if parse else None, turn, user_text,
                                goals=goals)

    if not heard:
        prefix = ""
        return reply(kept, RobotAct.NOT_UNDERSTOOD, t.render("repeat"))
    if answer is not None and state.is_open and state.candidates:
        prefix = ""
        if answer is Answer.YES and len(state.candidates) == 1:
            (target,) = state.candidates
            goal = FetchGoal(target)
            return reply(DialogueState(state.candidates, state.query, turn, goal),
                         RobotAct.CONFIRM, t.render("confirm", name=_name(kb, target)))
        if answer is Answer.NO and len(state.candidates) == 1:
            return reply(DialogueState(turns=turn), RobotAct.ASK, t.render("declined"))
        return reply(kept, RobotAct.ASK, _count_text(t, "ask", state.query, state.candidates,
                                                       kb) if state.query is not None
                     else t.render("which"))
    if parse is None:
        if skipped:
            prefix = ""
            return reply(kept, RobotAct.NOT_UNDERSTOOD,
                         t.render("not_understood_words", words=quote_words(skipped)))
        return reply(kept, RobotAct.NOT_UNDERSTOOD, t.render("not_understood"))
    if not parse.complete:
        # never ground a partial reading as if it were the whole sentence
        prefix = ""
        if open_words:
            word = open_words[0]
            options = category_options(kb, t.options_up_to)
            pending = PendingWord(user_text, word, options)
            text = t.render("ask_word" if options else "ask_word_open", word=word,
                            options=or_list(options))
            return reply(replace(kept, pending=pending), RobotAct.CLARIFY, text)
        return reply(kept, RobotAct.CLARIFY,
                     t.render("rephrase", words=quote_words(parse.skipped_content)))
    try:
        result = ground(parse.lf)
    except PipelineError:
        return reply(kept, RobotAct.NOT_UNDERSTOOD, t.render("not_understood"))
    resolved = (Resolved(result.ids, result.certain, result.notes)
                if isinstance(result, Grounding) else Resolved(frozenset(result),
                                                                frozenset(result)))
    grounding = resolved.ids
    lf = parse.lf

    def no_match(description_lf: Term) -> tuple[DialogueState, Reply]:
        phrase = describe(description_lf, kb) or Phrase("object")
        which = "no_match_open" if state.is_open else "no_match"
        return reply(kept, RobotAct.NO_MATCH,
                     t.render(which, description=phrase.singular(), bare=phrase.bare()))

    if parse.act in (UserAct.COUNT, UserAct.YESNO):
        which, text = answer_question(t, parse.act, lf, resolved, kb)
        if not grounding:
            return reply(kept, RobotAct.ANSWER, text)
        new = DialogueState(grounding, lf, turn, None)
        return reply(new, RobotAct(which), text)
    if not resolved.decided and grounding:
        if state.is_open and state.candidates is not None and (
                parse.act is UserAct.INFORM or bool(grounding & state.candidates)):
            resolved = resolved.within(state.candidates)
            query = combine_queries(state.query, lf)
        else:
            query = lf
        if resolved.ids:
            new = DialogueState(resolved.ids, query, turn, None)
            act = RobotAct.CHECK if len(resolved.ids) == 1 else RobotAct.ASK
            return reply(new, act, undecided_text(t, resolved, kb))
    if parse.act is UserAct.QUERY:
        if not grounding:
            return no_match(lf)
        new = DialogueState(grounding, lf, turn, None)
        if len(grounding) == 1:
            (only,) = grounding
            text = _count_text(t, "only_one", lf, grounding, kb, name=_name(kb, only))
            return reply(new, RobotAct.ANSWER, text)
        return reply(new, RobotAct.ASK, _count_text(t, "count", lf, grounding, kb))

    narrowing = state.is_open and state.candidates is not None and (
        parse.act is UserAct.INFORM or bool(grounding & state.candidates))
    if narrowing:
        assert state.candidates is not None
        candidates = grounding & state.candidates
        query = combine_queries(state.query, lf)
        if not candidates:
            return no_match(query)
    else:
        if not grounding:
            return no_match(lf)
        candidates, query = grounding, lf
    if parse.plural and not skipped and parse.act is UserAct.REQUEST:
        order = tuple(sorted(candidates))
        goals = tuple(FetchGoal(i) for i in order)
        new = DialogueState(candidates, query, turn, goals[0])
        return reply(new, RobotAct.CONFIRM, t.render("fetch_all", names=names_text(kb, order)),
                     goals)
    if len(candidates) == 1 and skipped:
        (target,) = candidates
        new = DialogueState(candidates, query, turn, None)
        return reply(new, RobotAct.CHECK, t.render("check", name=_name(kb, target)))
    if len(candidates) == 1:
        (target,) = candidates
        goal = FetchGoal(target)
        new = DialogueState(candidates, query, turn, goal)
        return reply(new, RobotAct.CONFIRM, t.render("confirm", name=_name(kb, target)))
    new = DialogueState(candidates, query, turn, None)
    return reply(new, RobotAct.ASK, _count_text(t, "ask", query, candidates, kb))


def _count_text(t: ReplyTemplates, which: str, lf: Term, ids: frozenset[int],
                kb: KnowledgeBase, name: str = "") -> str:
    phrase = describe(lf, kb) or Phrase("object")
    n = len(ids)
    names = [f"the {_name(kb, i)}" for i in sorted(ids)]
    listed = names[0] if n == 1 else ", ".join(names[:-1]) + f" and {names[-1]}"
    if 1 < n <= t.list_up_to and which in ("ask", "count"):
        which = f"{which}_listed"
    return t.render(which, be="is" if n == 1 else "are", count=phrase.counted(n),
                    description=phrase.singular(), bare=phrase.bare(), name=name,
                    names=listed)


_YES = frozenset({"yes", "yeah", "yep", "yup", "ok", "okay", "sure", "right", "correct",
                  "exactly", "please", "it", "that", "one", "do", "i", "fine", "good", "thanks",
                  "thank", "you", "is"})
_YES_HEADS = frozenset({"yes", "yeah", "yep", "yup", "ok", "okay", "sure", "right", "correct",
                        "exactly", "fine"})
_NO = frozenset({"no", "nope", "not", "that", "one", "it", "is", "wrong", "thanks", "thank",
                 "you", "please", "do", "don't", "dont", "n't", "i", "other", "the"})
_NO_HEADS = frozenset({"no", "nope", "wrong"})


def yes_no(text: str) -> Answer | None:
    """:attr:`Answer.YES` for "yes", "ok please", "yes, that one"; :attr:`Answer.NO` for
    "no", "nope, not that one"; ``None`` for anything else (a sentence with content)."""
    words = tokenize(text, limit=200)
    if not words or len(words) > 6:
        return None
    if words[0] in _YES_HEADS and all(w in _YES for w in words):
        return Answer.YES
    if words[0] in _NO_HEADS and all(w in _NO for w in words):
        return Answer.NO
    return None


# ---------------------------------------------------------------------- the manager
@dataclass(slots=True)
class DialogueManager:
    """A dialogue over one KB: ``turn(text)`` parses, grounds and steps the state.

    ``turn(text, confidence)`` with a speech-recognition confidence below
    ``min_confidence`` asks the user to repeat instead (the default 0 accepts all).

    The parser is extended with the KB's object names and categories
    (:meth:`SemanticParser.with_names`) so that objects the lexicon lacks can be named.
    The state is replaced, never mutated: :attr:`state` is the value after the last turn
    and :attr:`history` the replies so far. Words learned from the user's answers
    (:mod:`pipeline.dialogue.clarify`) extend :attr:`parser` for the rest of the session
    and are kept in :attr:`learned` (entries and examples for the training dataset).
    """

    parser: SemanticParser
    kb: KnowledgeBase
    templates: ReplyTemplates = field(default_factory=ReplyTemplates)
    state: DialogueState = field(default_factory=DialogueState)
    history: list[Reply] = field(default_factory=list)
    min_confidence: float = 0.0
    learned: list[LearnedWord] = field(default_factory=list)
    _ground: GroundFn | None = None

    def __post_init__(self) -> None:
        names = [o.name for o in self.kb.objects] + sorted(self.kb.categories)
        self.parser = self.parser.with_names(names)
        if self._ground is None:
            self._ground = Grounder(self.kb).evaluate

    @classmethod
    def default(cls, kb: KnowledgeBase) -> DialogueManager:
        """A manager with the seed-lexicon parser."""
        return cls(SemanticParser.default(), kb)

    def best_parse(self, text: str) -> Parse | None:
        parses: Sequence[Parse] = self.parser.parse(text, k=1)
        return parses[0] if parses else None

    def unknown_words(self, text: str) -> tuple[str, ...]:
        """The words of ``text`` that no lexical entry knows."""
        limit = self.parser.config.max_chars
        return tuple(w for w in tokenize(text, limit=limit)
                     if not self.parser.lexicon.known_word(w))

    def open_words(self, parse: Parse | None) -> tuple[str, ...]:
        """The skipped content words of ``parse`` no entry knows (asked about)."""
        if parse is None:
            return ()
        return tuple(w for w in parse.skipped_content
                     if word_kind(w, self.parser.lexicon) == "open")

    def turn(self, text: str, confidence: float | None = None) -> Reply:
        """The robot's reply to one user sentence; advances :attr:`state`."""
        assert self._ground is not None
        heard = confidence is None or confidence >= self.min_confidence
        answer = yes_no(text) if heard else None
        try:
            parse = self.best_parse(text) if heard and answer is None else None
        except SentenceTooLongError:
            return self._too_long(text)
        learned: LearnedWord | None = None
        pending = self.state.pending
        said = text
        if pending is not None and parse is not None:
            learned = learned_word(pending, parse)
            if learned is not None:
                meaning = describe(parse.lf, self.kb) or Phrase("object")
                self.parser = self.parser.with_lexicon(
                    self.parser.lexicon.with_entries([learned.entry]))
                said = pending.sentence
                parse = self.best_parse(said)
                learned = with_example(learned, parse)
                self.learned.append(learned)
        unknown = self.unknown_words(said) if heard and answer is None and parse is None else ()
        self.state, out = step(self.state, parse, self.kb, self._ground, self.templates,
                               user_text=text, unknown_words=unknown, heard=heard,
                               answer=answer, open_words=self.open_words(parse))
        if learned is not None:
            head = self.templates.render("learned", word=learned.word,
                                         meaning=meaning.singular())
            out = replace(out, text=f"{head} {out.text}", learned=learned)
        self.history.append(out)
        return out

    def _too_long(self, text: str) -> Reply:
        self.state = replace(self.state, turns=self.state.turns + 1, pending=None)
        out = Reply(self.templates.render("too_long"), RobotAct.NOT_UNDERSTOOD, None,
                    self.state.candidates or frozenset(), turn=self.state.turns,
                    user_text=text)
        self.history.append(out)
        return out

    def reset(self) -> None:
        """Forget the candidates and the goal (a new dialogue)."""
        self.state = DialogueState()
        self.history.clear()
