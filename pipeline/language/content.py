"""Content and function words: when a reading of a sentence is *complete*.

A parse may skip words it cannot use. Skipping a function word ("the", "please", "is")
leaves the meaning intact; skipping a content word ("not", "beverage", "leftmost",
"between") does not: the reading then says less than the user did, and acting on it can
fetch the wrong object. A reading is **complete** when it skipped no content word.

A skipped word is classified, in this order:

1. :data:`ALWAYS_CONTENT`, a closed list of negations, quantifiers, connectives that
   change a set ("or", "but", "except"), number words, ordinals and spatial words
   ("between", "near", "beside"), and superlatives (a word of at least six letters
   ending in "-most" or "-est": "leftmost", "nearest"): content;
2. :data:`FUNCTION_WORDS`, a closed list of English function words (articles and
   demonstratives, pronouns, auxiliaries and copulas, subordinators, the grammatical
   prepositions "of", "to", "for", politeness and discourse words, light adverbs and
   request verbs): function;
3. a word the lexicon knows: content when some entry containing it has a semantics with
   a predicate other than the generic ``object`` (nouns, relations such as "in front
   of"), else function (determiners, copulas, request phrases, "on the table");
4. any other word (no entry knows it: an open-class word such as "beverage"): content.

:func:`word_kind` tells the dialogue what kind of content word was skipped: ``"open"``
(case 4: ask what it means, e.g. which category) or ``"grammar"`` (cases 1 and 3: a
construction the grammar cannot use here; ask the user to rephrase).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Literal, Protocol

__all__ = ["ALWAYS_CONTENT", "FUNCTION_WORDS", "WordKind", "content_words", "is_content_word",
           "word_kind"]

WordKind = Literal["function", "open", "grammar"]

ALWAYS_CONTENT: frozenset[str] = frozenset({
    # negation
    "not", "no", "never", "none", "nothing", "nobody", "neither", "nor", "without",
    "except", "but", "besides", "other", "else", "instead",
    # quantifiers and aggregates
    "all", "every", "each", "both", "only", "most", "least", "many", "much", "few",
    "several", "either", "how", "more", "less", "fewer", "same", "different",
    # connectives that change a set
    "or",
    # numbers and ordinals
    "zero", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    "first", "second", "third", "fourth", "fifth", "last", "next", "middle",
    # spatial prepositions, adverbs and adjectives beyond the lexicon's relations
    "between", "among", "amongst", "beside", "near", "nearby", "close",
    "closer", "far", "farther", "further", "around", "inside", "outside", "within",
    "across", "along", "against", "toward", "towards", "opposite", "center",
    "centre", "corner", "edge", "side", "left", "right", "front", "back", "top",
    "bottom", "upper", "lower", "higher", "taller", "bigger", "smaller", "larger",
})

_SUPERLATIVE_ENDINGS = ("most", "est")
_MIN_SUPERLATIVE = 6  # "leftmost", "nearest", "highest"; not "best", "rest", "most"

FUNCTION_WORDS: frozenset[str] = frozenset({
    # articles, demonstratives, indefinite determiners
    "the", "a", "an", "this", "that", "these", "those", "some", "any", "one", "ones",
    # pronouns
    "i", "me", "my", "mine", "myself", "you", "your", "yours", "we", "us", "our", "he",
    "him", "his", "she", "her", "it", "its", "they", "them", "their", "something",
    "anything", "there", "here",
    # auxiliaries, copulas, modals
    "is", "are", "was", "were", "be", "been", "being", "am", "do", "does", "did", "have",
    "has", "had", "would", "will", "can", "could", "shall", "should", "may", "might",
    "must",
    # subordinators, relative and question words, coordination
    "which", "who", "whom", "whose", "what", "where", "when", "and", "then", "so", "as",
    "if", "because",
    # grammatical prepositions and particles
    "of", "to", "for", "up", "please",
    # politeness and discourse
    "thanks", "thank", "hey", "hi", "hello", "ok", "okay", "well", "oh", "um", "uh",
    "er", "robot", "kejia", "sir", "yes", "yeah",
    # light adverbs
    "just", "really", "very", "now", "also", "too", "actually", "maybe", "perhaps",
    "kindly", "quickly", "exactly", "directly", "still", "again",
    # request and perception verbs (the act, not the referent)
    "want", "wanna", "like", "love", "need", "wish", "prefer", "give", "bring", "get",
    "fetch", "take", "hand", "pass", "grab", "pick", "deliver", "find", "show", "tell",
    "see", "know", "mean", "meant", "think", "looking", "look", "choose", "let",
})


class _Vocabulary(Protocol):
    def known_word(self, word: str) -> bool: ...

    def content_word(self, word: str) -> bool: ...


def word_kind(word: str, lexicon: _Vocabulary) -> WordKind:
    """``"function"``, ``"grammar"`` (a known or closed-class content word) or ``"open"``
    (a content word no entry knows)."""
    if word in ALWAYS_CONTENT or (len(word) >= _MIN_SUPERLATIVE
                                  and word.endswith(_SUPERLATIVE_ENDINGS)):
        return "grammar"
    if word in FUNCTION_WORDS:
        return "function"
    if lexicon.known_word(word):
        return "grammar" if lexicon.content_word(word) else "function"
    return "open"


def is_content_word(word: str, lexicon: _Vocabulary) -> bool:
    """Whether skipping ``word`` loses meaning (see the module's rules)."""
    return word_kind(word, lexicon) != "function"


def content_words(words: Iterable[str], lexicon: _Vocabulary) -> tuple[str, ...]:
    """The content words among ``words``, in order, each occurrence once."""
    return tuple(w for w in words if is_content_word(w, lexicon))
