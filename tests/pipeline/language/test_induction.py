"""GENLEX's candidates and their starting weights (pipeline.language.induction)."""

from __future__ import annotations

from pipeline.language import Lexicon, SemanticParser, canonical, parse_lf
from pipeline.language.induction import Cooccurrence, candidate_weight, genlex
from pipeline.language.lexicon import parse_entry

SMALL = """
rule bare_noun: N => NP : lambda f. f
the := NP/N : lambda f. f
one of the := NP/N : lambda f. f
coke := N : lambda x. coke(x)
water := N : lambda x. water(x)
"""


def _rel(head: str, rel: str, landmark: str):
    return canonical(parse_lf(f"lambda x. exists y. {head}(x) & {rel}(x, y) & {landmark}(y)"))


def test_a_known_function_word_next_to_the_unknown_one_gets_categories_not_predicates() -> None:
    parser = SemanticParser(Lexicon.loads(SMALL))
    assert parser.lexicon.known_word("of") and not parser.lexicon.content_word("of")
    gold = _rel("coke", "left_rel", "water")
    only_unknown = {c.key for c in genlex("the coke left of the water", gold, parser,
                                          max_known=0)}
    assert all(k.startswith("left := ") for k in only_unknown)
    keys = {c.key for c in genlex("the coke left of the water", gold, parser, max_known=2)}
    # "left" a relation word, "of" what makes it a preposition
    assert "left := REL : lambda w. lambda x. left_rel(w, x)" in keys
    assert any(k.startswith("of := (PP/NP)\\REL : ") for k in keys)
    # a function word takes no predicate; a known content word keeps its meaning
    assert not any(k.startswith("of := ") and "left_rel" in k for k in keys)
    assert not any(k.startswith("water := ") for k in keys)
    assert "left of := PP/NP : lambda g. lambda x. exists y. left_rel(x, y) & g(y)" in keys


def test_association_prefers_the_word_that_comes_with_the_predicate_and_only_with_it() -> None:
    sents = ["the coke in front of the water"] * 3 + ["the water in back of the coke"]
    lfs = [_rel("coke", "front_rel", "water")] * 3 + [_rel("water", "behind_rel", "coke")]
    cooc = Cooccurrence(sents, lfs)
    lexicon = Lexicon.loads(SMALL)

    def weight(line: str) -> float:
        return candidate_weight(parse_entry(line, "genlex")[0], lexicon, cooc)

    pp = ":= PP/NP : lambda g. lambda x. exists y. {}(x, y) & g(y)"
    # "in" comes with front_rel three times in four: "back" is behind_rel, not "in"
    assert weight(f"back {pp.format('behind_rel')}") > weight(f"in {pp.format('behind_rel')}")
    assert weight(f"front {pp.format('front_rel')}") > weight(f"in {pp.format('front_rel')}")
    assert weight(f"in {pp.format('front_rel')}") > weight(f"in {pp.format('behind_rel')}")
    # a known word costs, and a phrase with one costs more per word: split at known words
    assert weight(f"front {pp.format('front_rel')}") > weight(
        f"front of {pp.format('front_rel')}")
    # an entry without a predicate has no association: only the base cost
    assert weight("in := PP/PP : lambda p. p") == weight("back := PP/PP : lambda p. p")


def test_a_known_noun_keeps_its_category_even_as_a_focus_word() -> None:
    """A noun of generic meaning ("item": object) is not a function word: proposing a
    filler category for it let "a food item that ..." attach the clause to either noun."""
    parser = SemanticParser(Lexicon.loads(SMALL + "item := N : lambda x. object(x)\n"))
    assert not parser.lexicon.content_word("item")  # generic, yet a noun
    gold = _rel("coke", "left_rel", "water")
    sentence = "the coke item left of the water"
    keys = {c.key for c in genlex(sentence, gold, parser,
                                  focus={"coke", "item", "left", "of"})}
    assert keys and not any(k.startswith("item := ") for k in keys)
    assert any(k.startswith("left := ") for k in keys)  # the other focus words still learn
    # next to an unknown word, too
    keys = {c.key for c in genlex(sentence, gold, parser, max_known=2)}
    assert not any(k.startswith("item := ") for k in keys)
