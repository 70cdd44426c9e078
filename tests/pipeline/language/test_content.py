"""Complete readings (issue 13): no content word is skipped silently.

Every example sentence of issue 13's first list, and held-out phrasings of the same
kinds, is either grounded to the right set on the Table 1 KB or reported incomplete
with the content words it left out: never a confident wrong set.
"""

from __future__ import annotations

import pytest

from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase
from pipeline.language import (
    ALWAYS_CONTENT,
    FUNCTION_WORDS,
    SemanticParser,
    SentenceTooLongError,
    content_words,
    is_content_word,
    word_kind,
)


@pytest.fixture(scope="module")
def parser(table1_kb: KnowledgeBase) -> SemanticParser:
    return SemanticParser.default().with_names(
        [o.name for o in table1_kb.objects] + sorted(table1_kb.categories))


class Undecided(frozenset[int]):
    """The objects a sentence may denote where the Table 1 KB cannot decide (no geometry,
    relations that do not order the objects): the grounding must say so."""


# sentence -> the right set on Table 1, written by hand from the KB's rows (Undecided: the
# relation graph cannot decide, and the grounding must say it is undecided); None: a
# construction the fragment lacks, the reading must be incomplete.
_ISSUE: dict[str, frozenset[int] | None] = {
    "the drink that is not a bottle": frozenset({2, 4}),
    "the beverage behind a can": None,
    "the box that the water is in front of": frozenset({2}),
    # drinks 1, 2, 4, 6: 1 left of 2 and 4, 2 left of 4; nothing orders 1 and 6
    "the leftmost drink": Undecided({1, 6}),
    # snacks 5 and 7: 5 left of the water 6, 7 right of it: neither is between the other
    "the snack closest to the water": Undecided({5, 7}),
    # pretz 5 left of water 6 left of barbecue chip 7
    "the bottle between the pretz and the barbecue chip": frozenset({6}),
    "the food which is not below a box": frozenset({8}),
    "a drink or a snack": frozenset({1, 2, 4, 5, 6, 7}),
    "not a bottle": frozenset({2, 3, 4, 5, 7, 8}),  # the bottles are 1 and 6
    # behind a box (2, 4, 5): only the amsa 1, behind the pretz 5
    "that is not behind the box": frozenset({2, 3, 4, 5, 6, 7, 8}),
    "the can beside the water": Undecided({3, 7}),
    "how many drinks are behind the can?": frozenset({2, 4}),
    "is there a food under a box?": frozenset({3}),  # the porridge, under the ice tea
    "anything but the water": frozenset({1, 2, 3, 4, 5, 7, 8}),
    "the rightmost drink": Undecided({4, 6}),  # 1, 2 left of 4; nothing orders 4 and 6
    "the frontmost drink": Undecided({4, 6}),  # the water 6 is in front of 1 and 2
    "the can nearest to the water": Undecided({3, 7}),  # 7 is between 8 and the water
    "the can farthest from the water": Undecided({3, 8}),
    "the can next to the water": Undecided({3, 7}),  # 7 separates 8 from the water
    "the can near the water": Undecided({3, 7}),
    # the food 3 and 8: left of 3 is 1, left of 8 are 5, 6, 7; behind the snacks: 1, 2, 3, 4
    "left of the food and behind the snack": frozenset({1}),
    "bring me all the drinks behind the can": frozenset({2, 4}),
}
_HELD_OUT: dict[str, frozenset[int] | None] = {
    "the can that is not a snack": frozenset({3, 8}),
    "give me the drink which isn't behind the pretz": frozenset({2, 4, 6}),
    "the soda behind a can": None,
    "the food that the pretz is to the left of": frozenset({8}),
    "the rightmost snack": frozenset({7}),  # snacks 5 and 7: 7 is right of 5
    "the can nearest to the porridge": Undecided({7, 8}),
    "the bottle beside the pretz": Undecided({1, 6}),
    "any box except the pretz": frozenset({2, 4}),
    "the highest box": Undecided({2, 4, 5}),
    "the second bottle from the left": Undecided({1, 6}),
    "a snack or a can": frozenset({3, 5, 7, 8}),
    "no food": None,
}


@pytest.mark.parametrize("sentence", [*_ISSUE, *_HELD_OUT])
def test_right_set_or_reported_incomplete(parser: SemanticParser, table1_kb: KnowledgeBase,
                                          sentence: str) -> None:
    want = {**_ISSUE, **_HELD_OUT}[sentence]
    parses = parser.parse(sentence, k=1)
    if not parses:
        assert want is None
        return  # not understood at all: nothing is grounded
    best = parses[0]
    if best.complete:
        assert want is not None, f"{sentence!r}: complete reading {best.lf_text} for a "
        got = Grounder(table1_kb).evaluate(best.lf)
        assert set(got.ids) == set(want), best.lf_text
        assert got.decided is not isinstance(want, Undecided), (best.lf_text, got)
        if not got.decided:
            assert got.notes
    else:
        assert want is None, (sentence, best.skipped_content)
        assert best.skipped_content, best
        assert set(best.skipped_content) <= set(best.skipped)


def test_words_beyond_the_fragment_are_named(parser: SemanticParser) -> None:
    def skipped(text: str) -> tuple[str, ...]:
        return parser.parse(text, k=1)[0].skipped_content

    assert skipped("the beverage behind a can") == ("beverage",)
    assert "neither" in skipped("the drink that is neither a bottle nor a can")
    assert skipped("no food") == ("no",)


def test_paper_sentences_stay_complete(parser: SemanticParser,
                                       table1_kb: KnowledgeBase) -> None:
    g = Grounder(table1_kb)
    for text, want in (("the drink to the right of a food", {4}), ("I want food", {3, 8}),
                       ("The food is below a box", {3}),
                       ("Tell me what objects are on the table?", set(range(1, 9))),
                       ("could you please bring me the water", {6}),
                       ("I would like the drink which is on top of the porridge", {2})):
        best = parser.parse(text, k=1)[0]
        assert best.complete, (text, best.skipped)
        assert set(g.ground(best.lf)) == want, text


def test_skipped_function_words_keep_a_reading_complete(parser: SemanticParser) -> None:
    best = parser.parse("um well I want the food", k=1)[0]
    assert best.skipped == ("um", "well") and best.complete
    assert best.to_json_dict()["complete"] is True
    assert best.to_json_dict()["skipped_content"] == []


def test_word_classes(parser: SemanticParser) -> None:
    lex = parser.lexicon
    assert not ALWAYS_CONTENT & FUNCTION_WORDS
    for w in ("the", "a", "please", "is", "which", "me", "of", "want"):
        assert word_kind(w, lex) == "function", w
    for w in ("not", "no", "every", "only", "or", "except", "between", "near", "second",
              "leftmost", "nearest", "highest"):
        assert word_kind(w, lex) == "grammar", w
    # known to the lexicon with a meaning: nouns, relation words
    for w in ("water", "drink", "drinks", "front", "behind", "left", "under"):
        assert word_kind(w, lex) == "grammar" and is_content_word(w, lex), w
    # known only in meaningless entries ("on the table" is every object)
    assert word_kind("table", lex) == "function"
    # open-class words no entry knows
    for w in ("beverage", "soda", "zorg", "mug"):
        assert word_kind(w, lex) == "open", w
    assert content_words(["the", "beverage", "not", "please"], lex) == ("beverage", "not")


def test_long_sentences_are_rejected_with_the_limit(parser: SemanticParser) -> None:
    text = " and ".join(["the drink to the left of a food"] * 4)  # 35 known words
    with pytest.raises(SentenceTooLongError, match=r"35 words .* at most 24"):
        parser.parse(text)
    # up to the bound, parsed whole
    best = parser.parse("the drink to the left of a food which is behind the box "
                        "that is on top of the can", k=1)
    assert best and best[0].complete


def test_training_and_evaluation_count_a_too_long_example_as_unparsed() -> None:
    from pipeline.language import SentenceLF, evaluate

    long_text = " and ".join(["the drink to the left of a food"] * 4)
    examples = [SentenceLF.of(long_text, "lambda x. drink(x)"),
                SentenceLF.of("the water", "lambda x. water(x)")]
    report = evaluate(SemanticParser.default(), examples)
    assert (report.n, report.correct, report.no_parse) == (2, 1, 1)
