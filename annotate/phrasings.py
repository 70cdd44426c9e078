"""The English of the WEG generator: relation phrases, request frames, synonyms, families.

Every phrasing carries a tag id (the first of each pair) that the generator records in
an example's ``tags`` (``rel=...``, ``frame=...``, ``noun=...``), so that training can
hold out whole phrasings.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum
from types import MappingProxyType

from pipeline.kb import Relation

__all__ = [
    "CONSTRUCT_FAMILIES",
    "DEFAULT_HOLDOUT",
    "FAMILIES",
    "FRAMES",
    "GAP_RELATION_PHRASES",
    "NOUN_SYNONYMS",
    "NP_FAMILIES",
    "RELATION_PHRASES",
    "SUPERLATIVES",
    "VERBS",
    "ConstructFamily",
    "Family",
    "article",
    "plural_form",
]

RELATION_PHRASES: Mapping[Relation, tuple[tuple[str, str], ...]] = MappingProxyType({
    Relation.LEFT: (("to-the-left-of", "to the left of"), ("left-of", "left of"),
                    ("on-the-left-of", "on the left of"),
                    ("on-the-left-side-of", "on the left side of"),
                    ("just-left-of", "just left of"),
                    ("to-the-left-hand-side-of", "to the left hand side of")),
    Relation.RIGHT: (("to-the-right-of", "to the right of"), ("right-of", "right of"),
                     ("on-the-right-of", "on the right of"),
                     ("on-the-right-side-of", "on the right side of"),
                     ("just-right-of", "just right of"),
                     ("to-the-right-hand-side-of", "to the right hand side of")),
    Relation.FRONT: (("in-front-of", "in front of"), ("just-in-front-of", "just in front of"),
                     ("directly-in-front-of", "directly in front of"),
                     ("closer-to-me-than", "closer to me than")),
    Relation.BEHIND: (("behind", "behind"), ("in-back-of", "in back of"),
                      ("just-behind", "just behind"), ("directly-behind", "directly behind"),
                      ("at-the-back-of", "at the back of"),
                      ("farther-away-than", "farther away than")),
    Relation.ABOVE: (("above", "above"), ("on-top-of", "on top of"), ("on", "on"),
                     ("over", "over"), ("stacked-on", "stacked on"), ("atop", "atop"),
                     ("resting-on", "resting on")),
    Relation.BELOW: (("below", "below"), ("under", "under"), ("beneath", "beneath"),
                     ("underneath", "underneath"), ("lying-under", "lying under")),
})
"""English forms of each relation: (tag id, text)."""

FRAMES: tuple[tuple[str, str], ...] = (
    ("none", "{np}"),
    ("i-want", "I want {np}"),
    ("i-would-like", "I would like {np}"),
    ("i-need", "I need {np}"),
    ("give-me", "give me {np}"),
    ("bring-me", "bring me {np}"),
    ("fetch", "fetch {np}"),
    ("get-me", "get me {np}"),
    ("could-you-get-me", "could you get me {np}"),
    ("can-you-bring-me", "can you bring me {np}"),
    ("please-hand-me", "please hand me {np}"),
    ("pass-me", "pass me {np}"),
    ("hand-me", "hand me {np}"),
    ("would-you-bring-me", "would you bring me {np}"),
    ("may-i-have", "may I have {np}"),
    ("i-am-looking-for", "I am looking for {np}"),
    ("id-like", "I'd like {np}"),
)
"""Request frames around a noun phrase: (tag id, template)."""

NOUN_SYNONYMS: Mapping[str, tuple[tuple[str, str], ...]] = MappingProxyType({
    "drink": (("beverage", "beverages"),),
    "food": (("food item", "food items"),),
    "snack": (("treat", "treats"),),
    "box": (("carton", "cartons"), ("package", "packages")),
    "can": (("tin", "tins"),),
    "object": (("item", "items"), ("thing", "things")),
})
"""Other words for some KB categories: (singular, plural); used at ``synonym_rate``."""

class Family(StrEnum):
    """A template family: the clause structure of a sentence (an example's ``family``)."""

    BARE = "bare"  # "bring me the drinks"
    REDUCED = "reduced"  # "I want the drink to the left of a food"
    RELATIVE_WHICH = "relative-which"  # "give me the drink which is left of a food"
    RELATIVE_THAT = "relative-that"  # "fetch the drinks that are behind the pretz"
    RELATIVE_VERB = "relative-verb"  # "the can standing beneath the ice tea"
    INFORM = "inform"  # "The food is below a box."
    QUERY = "query"  # "which drink is on the right of a food?"


class ConstructFamily(StrEnum):
    """The families of the constructs beyond the paper (issue 13 B; an example's
    ``family``), generated when :attr:`GeneratorConfig.constructs` asks for them."""

    NEGATION = "negation"  # "the drink that is not behind a box", "any box except the pretz"
    DISJUNCTION = "disjunction"  # "a drink or a snack"
    SUPERLATIVE = "superlative"  # "the leftmost drink", "the second can from the right"
    BETWEEN = "between"  # "the bottle between the pretz and the water"
    GAP = "gap"  # "the box that the water is in front of"
    COUNT = "count"  # "how many drinks are behind the beer?"
    YESNO = "yesno"  # "is there a food under the ice tea?"


CONSTRUCT_FAMILIES: tuple[ConstructFamily, ...] = tuple(ConstructFamily)
"""The construct families, in the order of :class:`ConstructFamily`."""

SUPERLATIVES: tuple[tuple[str, str], ...] = (
    ("leftmost", "left"), ("rightmost", "right"), ("frontmost", "front"),
    ("rearmost", "behind"), ("highest", "above"))
"""Superlatives by position: (word, rank order of ``rank_<order>``)."""

GAP_RELATION_PHRASES: Mapping[Relation, tuple[tuple[str, str], ...]] = MappingProxyType({
    Relation.LEFT: (("to-the-left-of", "to the left of"), ("left-of", "left of"),
                    ("on-the-left-side-of", "on the left side of")),
    Relation.RIGHT: (("to-the-right-of", "to the right of"), ("right-of", "right of")),
    Relation.FRONT: (("in-front-of", "in front of"),),
    Relation.BEHIND: (("behind", "behind"), ("at-the-back-of", "at the back of")),
    Relation.ABOVE: (("on-top-of", "on top of"), ("on", "on"), ("above", "above")),
    Relation.BELOW: (("under", "under"), ("below", "below"), ("underneath", "underneath")),
})
"""Relation phrases of object-gap relative clauses ("the box that the water is in front
of"): (tag id, text)."""

FAMILIES: tuple[Family, ...] = tuple(Family)
"""The template families (clause structures), in the order of :class:`Family`."""

NP_FAMILIES: tuple[Family, ...] = (Family.REDUCED, Family.RELATIVE_WHICH,
                                   Family.RELATIVE_THAT, Family.RELATIVE_VERB)
"""The families that write a noun phrase inside a request frame."""
VERBS: tuple[tuple[str, str, str], ...] = (
    ("stands", "which stands", "which stand"), ("sits", "that sits", "that sit"),
    ("standing", "standing", "standing"), ("located", "located", "located"),
    ("placed", "placed", "placed"))
"""Verbs of the ``relative-verb`` family: (tag id, singular, plural)."""

DEFAULT_HOLDOUT: tuple[str, ...] = (
    "family=relative-verb", "frame=could-you-get-me", "rel=on-the-left-side-of",
    "rel=underneath",
)
"""Tag patterns whose examples go to the ``test`` split by default (held-out phrasings)."""

_MASS = frozenset({"food", "water", "milk", "porridge", "cereal", "soup", "beer", "yogurt"})


def plural_form(word: str) -> str:
    """The English plural of a noun (mass nouns and words in -s stay as they are)."""
    if word in _MASS or word.endswith("s"):
        return word
    if word.endswith(("x", "z", "ch", "sh")):
        return word + "es"
    if len(word) > 1 and word.endswith("y") and word[-2] not in "aeiou":
        return word[:-1] + "ies"
    return word + "s"


def article(word: str) -> str:
    """``a`` or ``an`` before ``word``."""
    return "an" if word[:1].lower() in "aeiou" else "a"
