"""Asking about a word the robot does not know, and learning the answer.

A reading that skipped a content word (:attr:`pipeline.language.Parse.complete` false)
is never grounded as if it were complete. When the skipped word is one no lexical entry
knows (an open-class word such as "beverage"), the robot asks what it is, offering the
KB's kinds of object (:func:`category_options`): "I don't know 'beverage'. Is it a
drink, a food or a snack?". The answer ("a drink", "it is a drink", "drinks") is parsed;
when its reading is a complete noun phrase the word becomes a noun with that meaning
(:func:`learned_word`): a :class:`LearnedWord` holding the lexicon line
(``beverage := N : lambda x. drink(x)``) and a training example for the dataset (the
sentence that was asked about and its logical form with the new word understood).

The offered kinds are the *primary* categories of the KB's objects (the first category
each object lists, as in the paper's Table 1: drink, food, snack), most frequent first,
ties in order of first appearance, at most ``limit`` of them (default 3).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

from pipeline.kb import KnowledgeBase
from pipeline.language import LexEntry, Parse, SentenceLF, UserAct, format_lf
from pipeline.language.ccg import Primitive

__all__ = ["LearnedWord", "PendingWord", "category_options", "learned_word", "or_list",
           "with_example"]


@dataclass(frozen=True, slots=True)
class PendingWord:
    """A question the robot asked about ``word`` of ``sentence``; ``options`` are the
    categories it offered."""

    sentence: str
    word: str
    options: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class LearnedWord:
    """A word learned from the user's answer: the lexical entry (``lexicon_line``, the
    ``*.ccg`` form) and a training example (``sentence`` with its gold ``lf``) for the
    dataset (``docs/dialogue.md``, "Learning words")."""

    word: str
    entry: LexEntry
    sentence: str
    lf: str | None = None

    @property
    def lexicon_line(self) -> str:
        return self.entry.key

    def example(self) -> SentenceLF | None:
        """The training example (the dataset's ``SentenceLF``), when the sentence parsed
        completely with the word learned."""
        return None if self.lf is None else SentenceLF.of(self.sentence, self.lf)

    def to_json_dict(self) -> dict[str, Any]:
        return {"word": self.word, "lexicon": self.lexicon_line,
                "example": {"sentence": self.sentence, "lf": self.lf}}


def category_options(kb: KnowledgeBase, limit: int = 3) -> tuple[str, ...]:
    """The primary categories of ``kb``'s objects, most frequent first (see the module)."""
    counts: Counter[str] = Counter()
    order: dict[str, int] = {}
    for o in kb.objects:
        if o.categories:
            c = o.categories[0]
            counts[c] += 1
            order.setdefault(c, len(order))
    ranked = sorted(counts, key=lambda c: (-counts[c], order[c]))
    return tuple(ranked[: max(limit, 0)])


def _article(noun: str) -> str:
    return "an" if noun[:1].lower() in "aeiou" else "a"


def or_list(nouns: tuple[str, ...]) -> str:
    """``("drink", "food", "snack")`` -> "a drink, a food or a snack"."""
    items = [f"{_article(n)} {n}" for n in nouns]
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + f" or {items[-1]}"


def learned_word(pending: PendingWord, answer: Parse | None) -> LearnedWord | None:
    """The entry ``word := N : LF`` when ``answer`` is a complete reading of a noun
    phrase (a description, not a request for something else); else ``None``."""
    if answer is None or not answer.complete:
        return None
    if answer.category not in ("N", "NP") and not (
            answer.act is UserAct.INFORM and answer.category.startswith("S[dcl]")):
        return None
    words = tuple(pending.word.split())
    entry = LexEntry(words, Primitive("N"), answer.lf, "dialogue")
    return LearnedWord(pending.word, entry, pending.sentence, None)


def with_example(learned: LearnedWord, reparse: Parse | None) -> LearnedWord:
    """``learned`` with the logical form of its sentence once the word is known."""
    if reparse is None or not reparse.complete:
        return learned
    return LearnedWord(learned.word, learned.entry, learned.sentence, format_lf(reparse.lf))
