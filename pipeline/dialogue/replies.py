"""The robot's replies: templates, numbers as words, plurals, and LFs as noun phrases.

The dialogue manager decides *what* to say (ask, confirm, no match, ...); this module
says it. Replies come from :class:`ReplyTemplates` (override any of them), filled with
counts written as words up to twenty (``"two"``), plural nouns (``"drinks"``,
``"boxes"``, ``"kinds of food"`` for mass nouns) and descriptions realised from the
logical form of the user's query with the names the KB uses (:func:`describe`):
``lambda x. exists y. drink(x) & left_rel(x, y) & food(y)`` becomes
"drinks to the left of a food".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import (
    And,
    App,
    Const,
    Exists,
    Lambda,
    LanguageError,
    Pred,
    Term,
    Var,
    free_vars,
    predicate_name,
)
from pipeline.language.operators import BETWEEN, NEAR, NEXT, NOT

__all__ = [
    "Phrase",
    "ReplyTemplates",
    "count_phrase",
    "describe",
    "number_word",
    "plural",
    "quote_words",
]

_NUMBERS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine",
            "ten", "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen",
            "seventeen", "eighteen", "nineteen", "twenty")


def number_word(n: int) -> str:
    """``2`` -> ``"two"``; numbers above twenty stay digits."""
    return _NUMBERS[n] if 0 <= n < len(_NUMBERS) else str(n)


#: Nouns counted as "kinds of": "two kinds of food".
MASS_NOUNS = frozenset({"food", "water", "milk", "porridge", "cereal", "soup", "beer",
                        "yogurt", "juice", "tea", "coffee", "chocolate", "gum", "sauce"})
_IRREGULAR = {"person": "people", "knife": "knives", "glass": "glasses"}
_ALREADY_PLURAL = frozenset({"chips", "cookies", "crackers", "noodles", "peanuts",
                             "biscuits", "pringles", "pretz", "things", "objects"})


def plural(noun: str) -> str:
    """The plural of a (possibly multi-word) noun: box -> boxes, ice tea -> ice teas."""
    words = noun.split(" ")
    last = words[-1]
    if last in _IRREGULAR:
        last = _IRREGULAR[last]
    elif noun in _ALREADY_PLURAL or last in _ALREADY_PLURAL:
        pass
    elif last.endswith(("s", "x", "z", "ch", "sh")):
        last += "es"
    elif len(last) > 1 and last.endswith("y") and last[-2] not in "aeiou":
        last = last[:-1] + "ies"
    else:
        last += "s"
    return " ".join([*words[:-1], last])


def count_phrase(n: int, noun: str) -> str:
    """``(2, "drink")`` -> "two drinks"; ``(2, "food")`` -> "two kinds of food"."""
    if noun in MASS_NOUNS:
        return f"{number_word(n)} {'kind' if n == 1 else 'kinds'} of {noun}"
    return f"{number_word(n)} {noun if n == 1 else plural(noun)}"


def _article(noun: str) -> str:
    return "an" if noun[:1].lower() in "aeiou" else "a"


def quote_words(words: Sequence[str]) -> str:
    """``["zorg"]`` -> ``the word "zorg"``; two or more -> ``the words "a" and "b"``."""
    quoted = [f'"{w}"' for w in words]
    if len(quoted) == 1:
        return f"the word {quoted[0]}"
    return "the words " + ", ".join(quoted[:-1]) + f" and {quoted[-1]}"


# ---------------------------------------------------------------------- LF -> English
_RELATION_TEXT: Mapping[Relation, str] = {
    Relation.LEFT: "to the left of", Relation.RIGHT: "to the right of",
    Relation.FRONT: "in front of", Relation.BEHIND: "behind",
    Relation.ABOVE: "on top of", Relation.BELOW: "below",
}
_GENERIC = frozenset({"object", "thing", "objects", "things", "item", "entity"})
_SPATIAL_TEXT: Mapping[str, str] = {BETWEEN: "between", NEAR: "near", NEXT: "next to"}


@dataclass(frozen=True, slots=True)
class Phrase:
    """A description: a head noun (``"drink"``), noun adjuncts before it (``("food",)``
    for "food can") and the text after it (``"to the left of a food"``, possibly
    empty). ``name`` is true when the head is an object's name."""

    head: str
    rest: str = ""
    name: bool = False
    adjuncts: tuple[str, ...] = ()

    def _noun(self, n: int = 1) -> str:
        head = self.head if n == 1 else plural(self.head)
        return " ".join((*self.adjuncts, head))

    def bare(self) -> str:
        """Without a determiner: "drink to the left of a food"."""
        return " ".join(p for p in (self._noun(), self.rest) if p)

    def plural_bare(self) -> str:
        """Plural, no determiner: "drinks to the left of a food"."""
        return " ".join(p for p in (self._noun(2), self.rest) if p)

    def singular(self) -> str:
        """With an article ("a drink ...") or, for a name, "the porridge ..."."""
        det = "the" if self.name else _article(self._noun())
        return f"{det} {self.bare()}"

    def counted(self, n: int) -> str:
        """"two drinks to the left of a food", "two kinds of food"."""
        if self.head in MASS_NOUNS and not self.adjuncts:
            head = count_phrase(n, self.head)
        else:
            head = f"{number_word(n)} {self._noun(n)}"
        return f"{head} {self.rest}" if self.rest else head


def _words_of(predicate: str, kb: KnowledgeBase | None) -> tuple[str, bool]:
    """The English noun of a unary predicate, and whether it is an object name."""
    if kb is not None:
        for o in kb.objects:
            try:
                if predicate_name(o.name) == predicate:
                    return o.name, True
            except LanguageError:
                continue
        for c in sorted(kb.categories):
            try:
                if predicate_name(c) == predicate:
                    return c, False
            except LanguageError:
                continue
    return predicate.replace("_", " "), False


def _atoms(term: Term, out: list[Pred], bound: set[str]) -> bool:
    if isinstance(term, Pred) and term.name == NOT:
        out.append(term)  # described by its own phrase (describe's _negated)
        return True
    if isinstance(term, Pred):
        out.append(term)
        return all(isinstance(a, Var | Const) for a in term.args)
    if isinstance(term, And):
        return all(_atoms(c, out, bound) for c in term.conjuncts)
    if isinstance(term, Exists):
        bound.add(term.var)
        return _atoms(term.body, out, bound)
    return False


_CONST = "\x00const:"


def _constant_phrase(name: str, kb: KnowledgeBase | None) -> Phrase:
    if kb is not None and name.lstrip("-").isdigit():
        try:
            return Phrase(kb.object(int(name)).name, name=True)
        except PipelineError:
            pass
    return Phrase(name, name=True)


def describe(lf: Term, kb: KnowledgeBase | None = None) -> Phrase | None:
    """The noun phrase of an entity-typed LF of the conjunctive-existential fragment.

    ``None`` when the LF is outside it (the caller then says "objects").
    """
    if not isinstance(lf, Lambda) or isinstance(lf.body, Lambda | App):
        return None
    atoms: list[Pred] = []
    if not _atoms(lf.body, atoms, set()):
        return None
    unary: dict[str, list[str]] = {}
    edges: list[tuple[str, Relation, str]] = []
    spatial: list[tuple[str, str, tuple[str, ...]]] = []  # between, near, next to
    negated: list[tuple[str, Term]] = []
    for a in atoms:
        if a.name == NOT:
            used = sorted(free_vars(a))
            if len(used) != 1:
                return None
            negated.append((used[0], a.args[0]))
            continue
        names = [x.name if isinstance(x, Var) else _CONST + x.name
                 for x in a.args if isinstance(x, Var | Const)]
        if a.name in _SPATIAL_TEXT and len(names) == len(a.args):
            spatial.append((a.name, names[0], tuple(names[1:])))
        elif len(names) == 1:
            unary.setdefault(names[0], []).append(a.name)
        elif len(names) == 2:
            try:
                rel = Relation.from_predicate(a.name)
            except PipelineError:
                return None
            edges.append((names[0], rel, names[1]))
        else:
            return None

    def phrase(var: str, seen: frozenset[str]) -> Phrase:
        if var.startswith(_CONST):
            return _constant_phrase(var.removeprefix(_CONST), kb)
        preds = unary.get(var, [])
        specific = [p for p in preds if p not in _GENERIC]
        words = [_words_of(p, kb) for p in specific]
        names = [w for w, is_name in words if is_name]
        cats = [w for w, is_name in words if not is_name]
        # the most recent noun (conjoined queries put new constraints last) is the head
        if names:
            head, is_name = names[-1], True
            extra = [w for w in dict.fromkeys([*cats, *names]) if w != head]
        elif cats:
            head, is_name = cats[-1], False
            extra = [w for w in dict.fromkeys(cats) if w != head]
        else:
            head, is_name, extra = "object", False, []
        parts: list[str] = []
        seen = seen | {var}
        for x, rel, y in edges:
            if x == var and y not in seen:
                parts.append(f"{_RELATION_TEXT[rel]} {phrase(y, seen).singular()}")
            elif y == var and x not in seen:
                parts.append(f"{_RELATION_TEXT[rel.inverse]} {phrase(x, seen).singular()}")
        for name, x, others in spatial:
            if x == var and not seen & set(others):
                landmarks = [phrase(o, seen).singular() for o in others]
                parts.append(f"{_SPATIAL_TEXT[name]} {' and '.join(landmarks)}")
        for x, body in negated:
            if x == var:
                inner = describe(Lambda(x, body), kb)
                if inner is None:
                    return Phrase("object")
                if inner.rest:
                    parts.append(f"not {inner.rest}")
                else:
                    other = inner.singular() if inner.name else plural(inner.head)
                    parts.append(f"other than {other}")
        return Phrase(head, " and ".join(parts), is_name, tuple(extra))

    return phrase(lf.var, frozenset())


# ---------------------------------------------------------------------- templates
@dataclass(frozen=True, slots=True)
class ReplyTemplates:
    """The reply texts. Fields: ``{count}`` ("two drinks to the left of a food" or "two
    kinds of food"), ``{be}`` ("is"/"are"), ``{description}`` (singular, with an
    article: "a drink to the left of a food"), ``{name}`` (an object's KB name),
    ``{bare}`` (singular, no article: "drink to the left of a food"), ``{names}`` ("the
    porridge and the mushroom sauce"), ``{words}`` (quoted words not understood),
    ``{word}`` (the word asked about), ``{options}`` ("a drink, a food or a snack": the
    KB's primary categories, at most ``options_up_to``), ``{meaning}`` (what a learned
    word means: "a drink"), ``{notes}`` (why the KB cannot decide a set), ``{low}`` and
    ``{high}`` (the certain and the possible count), ``{plural}`` ("drinks behind a can").

    With ``list_up_to`` > 1, sets of at most that many candidates are named
    (``ask_listed``, ``count_listed``); the default 0 never lists (the paper's replies).
    """

    ask: str = "Ok, there {be} {count} on the table. Which one do you want?"
    count: str = "There {be} {count} on the table. Which one do you want?"
    ask_listed: str = "Ok, there {be} {count} on the table: {names}. Which one do you want?"
    count_listed: str = "There {be} {count} on the table: {names}. Which one do you want?"
    list_up_to: int = 0
    only_one: str = "There is {count} on the table: the {name}. Do you want it?"
    confirm: str = "Ok, you want the {name}. I will fetch it for you."
    no_match: str = "Sorry, there is no {bare} on the table."
    no_match_open: str = "Sorry, there is no {bare} on the table. Which one do you want?"
    not_understood: str = "Sorry, I did not understand that. Ask me for an object on the table."
    not_understood_words: str = ("Sorry, I did not understand {words}. Ask me for an object "
                                 "on the table.")
    unknown_words: str = "I did not understand {words}."
    repeat: str = "Sorry, I did not catch that. Could you say it again?"
    check: str = "Do you want the {name}?"
    declined: str = "Ok. Which object do you want?"
    which: str = "Which one do you want?"
    ask_word: str = "I don't know '{word}'. Is it {options}?"
    ask_word_open: str = "I don't know '{word}'. What is it?"
    rephrase: str = ("Sorry, I did not understand {words}, and I will not guess what you "
                     "meant. Could you say it another way?")
    learned: str = "Ok, '{word}' is {meaning}."
    too_long: str = "Sorry, that is too long for me. Could you say it in shorter sentences?"
    options_up_to: int = 3
    # counting, yes/no questions, several referents, undecided sets (questions.py)
    count_answer: str = "There {be} {count} on the table."
    count_none: str = "There are no {plural} on the table."
    count_undecided: str = ("I cannot tell exactly: {notes}. There are between {low} and "
                            "{high}: it could be {names}.")
    yes_one: str = "Yes, there is {count} on the table: the {name}. Do you want it?"
    yes_many: str = "Yes, there are {count} on the table. Which one do you want?"
    yes_no_none: str = "No, there is no {bare} on the table."
    undecided: str = "I cannot tell for sure: {notes}. It could be {names}. Which one do you want?"
    undecided_one: str = "I am not sure: {notes}. Do you want the {name}?"
    fetch_all: str = "Ok, you want {names}. I will fetch them for you one after the other."

    def render(self, which: str, **values: str) -> str:
        text: str = getattr(self, which).format(**values)
        return text[:1].upper() + text[1:]
