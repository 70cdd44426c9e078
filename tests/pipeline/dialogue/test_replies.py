"""Reply templates: numbers as words, plurals, LFs realised as noun phrases."""

from __future__ import annotations

import pytest

from pipeline.dialogue.replies import (
    Phrase,
    ReplyTemplates,
    count_phrase,
    describe,
    number_word,
    plural,
    quote_words,
)
from pipeline.language import parse_lf


@pytest.mark.parametrize(("n", "word"), [(0, "zero"), (1, "one"), (2, "two"), (8, "eight"),
                                         (13, "thirteen"), (20, "twenty"), (21, "21"),
                                         (1000, "1000")])
def test_number_words(n: int, word: str) -> None:
    assert number_word(n) == word


@pytest.mark.parametrize(("noun", "out"), [
    ("drink", "drinks"), ("box", "boxes"), ("can", "cans"), ("bottle", "bottles"),
    ("ice tea", "ice teas"), ("barbecue chip", "barbecue chips"), ("candy", "candies"),
    ("glass", "glasses"), ("cookies", "cookies"), ("mushroom sauce", "mushroom sauces"),
    ("toy", "toys"), ("dish", "dishes"), ("object", "objects"),
])
def test_plural(noun: str, out: str) -> None:
    assert plural(noun) == out


def test_count_phrases() -> None:
    assert count_phrase(2, "food") == "two kinds of food"
    assert count_phrase(1, "food") == "one kind of food"
    assert count_phrase(3, "drink") == "three drinks"
    assert count_phrase(1, "box") == "one box"
    assert count_phrase(25, "object") == "25 objects"


def test_quote_words() -> None:
    assert quote_words(["zorg"]) == 'the word "zorg"'
    assert quote_words(["a", "b", "c"]) == 'the words "a", "b" and "c"'


def test_describe_uses_kb_names(table1_kb) -> None:
    p = describe(parse_lf("lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"), table1_kb)
    assert p is not None
    assert p.counted(3) == "three drinks to the left of a food"
    assert p.singular() == "a drink to the left of a food"
    assert p.bare() == "drink to the left of a food"
    named = describe(parse_lf("lambda x. exists y. can(x) & below_rel(x, y) & ice_tea(y)"),
                     table1_kb)
    assert named is not None and named.singular() == "a can below the ice tea"
    name_head = describe(parse_lf("lambda x. ice_tea(x)"), table1_kb)
    assert name_head == Phrase("ice tea", name=True)
    assert name_head.singular() == "the ice tea"


def test_describe_nested_inverse_and_generic(table1_kb) -> None:
    nested = describe(parse_lf(
        "lambda x. exists y. exists z. can(x) & right_rel(x, y) & drink(y) & above_rel(y, z) "
        "& food(z)"), table1_kb)
    assert nested is not None
    assert nested.bare() == "can to the right of a drink on top of a food"
    inverse = describe(parse_lf("lambda x. exists y. box(y) & above_rel(y, x) & food(x)"),
                       table1_kb)
    assert inverse is not None and inverse.bare() == "food below a box"
    assert describe(parse_lf("lambda x. object(x)"), table1_kb) == Phrase("object")
    both = describe(parse_lf("lambda x. drink(x) & bottle(x)"), table1_kb)
    assert both is not None and both.counted(2) == "two drink bottles"


def test_describe_outside_the_fragment_is_none() -> None:
    assert describe(parse_lf("lambda f. lambda x. f(x)")) is None
    assert describe(parse_lf("food(3)")) is None
    assert describe(parse_lf("lambda x. x(a)")) is None


def test_templates_are_overridable_and_capitalised() -> None:
    t = ReplyTemplates(confirm="okay, {name} it is.")
    assert t.render("confirm", name="water") == "Okay, water it is."


def test_describe_constants(table1_kb) -> None:
    by_id = describe(parse_lf("lambda x. drink(x) & left_rel(x, 3)"), table1_kb)
    assert by_id is not None and by_id.singular() == "a drink to the left of the porridge"
    by_name = describe(parse_lf('lambda x. drink(x) & left_rel(x, "ice tea")'), table1_kb)
    assert by_name is not None and by_name.bare() == "drink to the left of the ice tea"
