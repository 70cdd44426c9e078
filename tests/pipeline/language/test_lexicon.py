"""The lexicon file format, tokenisation and the seed lexicon's coverage."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.language import Lexicon, parse_lf, predicate_name, seed_lexicon, tokenize
from pipeline.language.ccg import parse_category
from pipeline.language.errors import LexiconError
from pipeline.language.lexicon import parse_entry


def test_entry_line_with_alternatives() -> None:
    entries = parse_entry("to the left of | left of := PP/NP : "
                          "lambda g. lambda x. exists y. left_rel(x, y) & g(y)")
    assert [e.words for e in entries] == [("to", "the", "left", "of"), ("left", "of")]
    assert all(e.category == parse_category("PP/NP") for e in entries)


@pytest.mark.parametrize("line, where", [
    ("drink N : lambda x. drink(x)", "t.ccg:2"),
    ("drink := N/ : lambda x. drink(x)", "t.ccg:2"),
    ("drink := N : lambda x. drink(x", "t.ccg:2"),
    ("drink := N : lambda x. drink(x) & x", "t.ccg:2"),
    ("rule bad: N => : lambda f. f", "t.ccg:2"),
])
def test_errors_name_the_line(line: str, where: str) -> None:
    with pytest.raises(LexiconError, match=where):
        Lexicon.loads("# header\n" + line + "\n", name="t.ccg")


def test_text_round_trip() -> None:
    lex = seed_lexicon()
    again = Lexicon.loads(lex.dumps())
    assert {e.key for e in again.unique_entries()} == {e.key for e in lex.unique_entries()}
    assert again.rules == lex.rules


def test_plural_fallback_only_for_nouns() -> None:
    lex = Lexicon.loads("cup := N : lambda x. cup(x)\nthe := NP/N : lambda f. f\n")
    [(entry, feats)] = lex.lookup(("cups",))
    assert entry.words == ("cup",) and feats == ("morph:plural",)
    assert lex.lookup(("thes",)) == ()
    assert lex.known_word("cups") and not lex.known_word("saucer")


def test_tokenize() -> None:
    assert tokenize("I'd like the Ice-Tea, please!") == [
        "i", "would", "like", "the", "ice", "tea", "please"]
    assert tokenize("What's on the table?") == ["what", "is", "on", "the", "table"]
    assert tokenize("\x00\x1b[31m; rm -rf / #") == ["31m", "rm", "rf"]
    assert tokenize("x" * 100) == ["x" * 40]
    assert len(tokenize("a " * 10_000, limit=100)) == 50


@pytest.mark.parametrize("text, words", [
    ("I want the drínk", ["i", "want", "the", "drínk"]),  # precomposed accent
    ("I want the dri\u0301nk", ["i", "want", "the", "drínk"]),  # combining accent (NFKC)
    ("Der Müller-Käse, bitte!", ["der", "müller", "käse", "bitte"]),
    ("the crème brûlée", ["the", "crème", "brûlée"]),
    ("ÉCLAIR", ["éclair"]),
    ("我要牛奶", ["我要牛奶"]),  # no spaces in Chinese: one run is one word
    ("хочу молоко", ["хочу", "молоко"]),
    ("मुझे पानी चाहिए", ["मुझे", "पानी", "चाहिए"]),  # combining vowel signs stay inside
    ("the 牛奶 left of the cafe\u0301", ["the", "牛奶", "left", "of", "the", "café"]),
    ("ｆｕｌｌ　ｗｉｄｔｈ", ["full", "width"]),  # NFKC folds compatibility forms
])
def test_tokenize_is_unicode_aware(text: str, words: list[str]) -> None:
    assert tokenize(text) == words


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_tokens_are_whole_words_of_any_script(text: str) -> None:
    for word in tokenize(text):
        assert word and len(word) <= 40
        assert not any(ch.isspace() for ch in word)


@pytest.mark.parametrize("name, predicate", [
    ("Ice Tea", "ice_tea"), ("Café", "cafe"), ("crème brûlée", "creme_brulee"),
    ("牛奶", "u725b_u5976"), ("Ice 牛奶", "ice_u725b_u5976"), ("7up", "n7up"),
])
def test_predicate_names_of_any_script_are_ascii_identifiers(name: str, predicate: str) -> None:
    assert predicate_name(name) == predicate
    assert parse_lf(f"lambda x. {predicate}(x)")  # an identifier of the text form


def test_free_variables_in_entries_are_refused() -> None:
    with pytest.raises(LexiconError, match="free variable"):
        Lexicon.loads("cup := N : lambda x. left_rel(x, y)\n", name="t.ccg")


def test_seed_covers_the_paper_and_the_simulated_catalogue() -> None:
    from sim.objects import CATALOGUE

    lex = seed_lexicon()
    for name in CATALOGUE:
        words = tuple(tokenize(name))
        sems = {e.semantics for e, _ in lex.lookup(words)}
        assert parse_lf(f"lambda x. {predicate_name(name)}(x)") in sems, name
    for cat in ("drink", "food", "snack", "bottle", "box", "can", "object"):
        assert parse_lf(f"lambda x. {cat}(x)") in {e.semantics for e, _ in lex.lookup((cat,))}
    for phrase in ("to the left of", "left of", "on the left of", "to the right of",
                   "in front of", "behind", "above", "on top of", "on", "below", "under",
                   "beneath"):
        cats = lex.categories_of(tuple(phrase.split()))
        assert parse_category("PP/NP") in cats, phrase
