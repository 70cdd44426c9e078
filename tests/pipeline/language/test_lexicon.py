"""The lexicon file format, tokenisation and the seed lexicon's coverage."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.language.ccg import parse_category
from pipeline.language.errors import LexiconError
from pipeline.language.lexicon import Lexicon, parse_entry, seed_lexicon, tokenize
from pipeline.language.logic import parse_lf, predicate_name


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
        Lexicon.from_text("# header\n" + line + "\n", name="t.ccg")


def test_text_round_trip(tmp_path: Path) -> None:
    lex = seed_lexicon()
    path = tmp_path / "lex.ccg"
    lex.save(path)
    again = Lexicon.load(path)
    assert {e.key for e in again.unique_entries()} == {e.key for e in lex.unique_entries()}
    assert again.rules == lex.rules


def test_plural_fallback_only_for_nouns() -> None:
    lex = Lexicon.from_text("cup := N : lambda x. cup(x)\nthe := NP/N : lambda f. f\n")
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
