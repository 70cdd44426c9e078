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


# sentence -> the right set on Table 1 (None: no set is right without geometry or a
# construction the fragment lacks; the reading must then be incomplete)
_ISSUE = {
    "the drink that is not a bottle": {2, 4},
    "the beverage behind a can": {2, 4},
    "the box that the water is in front of": {2},
    "the leftmost drink": None,
    "the snack closest to the water": None,
    "the bottle between the pretz and the barbecue chip": {6},
    "the food which is not below a box": {8},
}
_HELD_OUT = {
    "the can that is not a snack": {3, 8},
    "give me the drink which isn't behind the pretz": {2, 4, 6},
    "the soda behind a can": {2, 4},
    "the food that the pretz is to the left of": {8},
    "the rightmost snack": None,
    "the can nearest to the porridge": None,
    "the bottle beside the pretz": None,
    "any box except the pretz": {2, 4},
    "the highest box": None,
    "the second bottle from the left": None,
    "a drink or a snack behind the can": None,
    "no food": None,
}


@pytest.mark.parametrize("sentence", [*_ISSUE, *_HELD_OUT])
def test_right_set_or_reported_incomplete(parser: SemanticParser, table1_kb: KnowledgeBase,
                                          sentence: str) -> None:
    want = {**_ISSUE, **_HELD_OUT}[sentence]
    parses = parser.parse(sentence, k=1)
    if not parses:
        return  # not understood at all: nothing is grounded
    best = parses[0]
    if best.complete:
        assert want is not None, f"{sentence!r}: complete reading {best.lf_text} for a "
        assert set(Grounder(table1_kb).ground(best.lf)) == want, best.lf_text
    else:
        assert best.skipped_content, best
        assert set(best.skipped_content) <= set(best.skipped)


def test_the_issue_examples_name_what_they_skip(parser: SemanticParser) -> None:
    def skipped(text: str) -> tuple[str, ...]:
        return parser.parse(text, k=1)[0].skipped_content

    assert skipped("the drink that is not a bottle") == ("not",)
    assert skipped("the beverage behind a can") == ("beverage",)
    assert "water" in skipped("the box that the water is in front of")
    assert skipped("the leftmost drink") == ("leftmost",)
    assert "closest" in skipped("the snack closest to the water")
    assert "between" in skipped("the bottle between the pretz and the barbecue chip")
    assert skipped("the food which is not below a box") == ("not",)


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
