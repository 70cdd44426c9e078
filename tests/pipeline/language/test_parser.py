"""The chart parser: the paper's sentences, many phrasings, ranking, robustness, models."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.language import (
    Lexicon,
    ModelError,
    ParserConfig,
    SemanticParser,
    SentenceTooLongError,
    UserAct,
    canonical,
    parse_lf,
    tokenize,
)


@pytest.fixture(scope="module")
def parser() -> SemanticParser:
    return SemanticParser.default()


DRINK_LEFT_FOOD = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"

# (sentence, gold LF, root category, act)
CASES = [
    ("the drink to the right of a food",
     "lambda x. exists y. drink(x) & right_rel(x, y) & food(y)", "NP", "request"),
    ("the food to the left of a drink",
     "lambda x. exists y. food(x) & left_rel(x, y) & drink(y)", "NP", "request"),
    ("I want the drink which is to the left of a food", DRINK_LEFT_FOOD, "S[req]", "request"),
    ("I want food", "lambda x. food(x)", "S[req]", "request"),
    ("The food is below a box", "lambda x. exists y. food(x) & below_rel(x, y) & box(y)",
     "S[dcl]", "inform"),
    ("Tell me what objects are on the table?", "lambda x. object(x)", "S[q]", "query"),
    ("what is on the table", "lambda x. object(x)", "S[q]", "query"),
    ("give me the drink that is left of a food", DRINK_LEFT_FOOD, "S[req]", "request"),
    ("bring me a drink on the left of the food, please", DRINK_LEFT_FOOD, "S[req]",
     "request"),
    ("Could you fetch me the drink to the left of a food?", DRINK_LEFT_FOOD, "S[req]",
     "request"),
    ("I would like a drink which stands to the left of some food", DRINK_LEFT_FOOD,
     "S[req]", "request"),
    ("I'd like the drinks left of the foods", DRINK_LEFT_FOOD, "S[req]", "request"),
    ("get me the ice tea on top of the porridge",
     "lambda x. exists y. ice_tea(x) & above_rel(x, y) & porridge(y)", "S[req]", "request"),
    ("the box above the can", "lambda x. exists y. box(x) & above_rel(x, y) & can(y)",
     "NP", "request"),
    ("fetch the can under the box", "lambda x. exists y. can(x) & below_rel(x, y) & box(y)",
     "S[req]", "request"),
    ("the snack in front of the amsa",
     "lambda x. exists y. snack(x) & front_rel(x, y) & amsa(y)", "NP", "request"),
    ("the bottle behind the barbecue chip",
     "lambda x. exists y. bottle(x) & behind_rel(x, y) & barbecue_chip(y)", "NP", "request"),
    ("the mushroom sauce beneath a drink",
     "lambda x. exists y. mushroom_sauce(x) & below_rel(x, y) & drink(y)", "NP", "request"),
    ("which drink is to the right of the porridge",
     "lambda x. exists y. drink(x) & right_rel(x, y) & porridge(y)", "S[q]", "query"),
    ("how many drinks are there", "lambda x. drink(x)", "S[count]", "count"),
    ("is there a food under a box", "lambda x. exists y. food(x) & below_rel(x, y) & box(y)",
     "S[yn]", "yesno"),
    ("the can behind the water and to the right of the amsa",
     "lambda x. exists y. exists z. can(x) & behind_rel(x, y) & water(y) & right_rel(x, z)"
     " & amsa(z)", "NP", "request"),
    ("the drink left of the can which is behind the water",
     "lambda x. exists y. exists z. drink(x) & left_rel(x, y) & can(y) & behind_rel(y, z)"
     " & water(z)", "NP", "request"),
    ("it is the one below a box", "lambda x. exists y. object(x) & below_rel(x, y) & box(y)",
     "S[dcl]", "inform"),
    ("I mean the acid milk", "lambda x. acid_milk(x)", "S[dcl]", "inform"),
]


@pytest.mark.parametrize("sentence, lf, category, act", CASES)
def test_best_parse(parser: SemanticParser, sentence: str, lf: str, category: str,
                    act: str) -> None:
    [best, *_] = parser.parse(sentence)
    assert best.lf == canonical(parse_lf(lf)), best.derivation
    assert best.lf_text == str(best.lf)
    assert (best.category, best.act) == (category, act)
    assert best.skipped == ()


def test_equal_logical_forms_are_merged(parser: SemanticParser) -> None:
    parses = parser.parse("I want the drink which is to the left of a food", k=50)
    assert len({p.lf for p in parses}) == len(parses)
    scores = [p.score for p in parses]
    assert scores == sorted(scores, reverse=True)


def test_attachment_ambiguity_gives_both_readings(parser: SemanticParser) -> None:
    parses = parser.parse("the drink behind the can which is right of a box", k=10)
    low = canonical(parse_lf("lambda x. exists y. exists z. drink(x) & behind_rel(x, y) & "
                             "can(y) & right_rel(y, z) & box(z)"))
    high = canonical(parse_lf("lambda x. exists y. exists z. drink(x) & behind_rel(x, y) & "
                              "can(y) & right_rel(x, z) & box(z)"))
    assert parses[0].lf == low  # late closure
    assert high in {p.lf for p in parses[1:]}


def test_unknown_words_are_skipped_with_a_penalty(parser: SemanticParser) -> None:
    clean = parser.parse("the drink to the left of a food")[0]
    noisy = parser.parse("the shiny drink to the left of a food")[0]
    assert noisy.lf == clean.lf
    assert noisy.skipped == ("shiny",)
    assert noisy.score < clean.score


def test_known_word_that_does_not_fit_is_skipped(parser: SemanticParser) -> None:
    best = parser.parse("the drink the")[0]
    assert best.lf == canonical(parse_lf("lambda x. drink(x)"))
    assert best.skipped == ("the",)


def test_nothing_known_gives_no_parse(parser: SemanticParser) -> None:
    assert parser.parse("") == []
    assert parser.parse("xyzzy plugh") == []
    assert parser.parse("?!") == []


def test_derivation_is_printable(parser: SemanticParser) -> None:
    best = parser.parse("the drink to the right of a food")[0]
    text = str(best.derivation)
    assert "'to the right of'" in text and "pp_postmod" in text
    assert best.derivation.to_json_dict()["category"] == "NP"


def test_with_names_adds_unknown_objects(parser: SemanticParser) -> None:
    assert parser.parse("the red mug")[0:1] == []  # "red", "mug" unknown: only "the" left
    p2 = parser.with_names(["red mug", "porridge"])
    best = p2.parse("the red mug behind the porridge")[0]
    assert best.lf == canonical(parse_lf(
        "lambda x. exists y. red_mug(x) & behind_rel(x, y) & porridge(y)"))
    assert p2.with_names(["porridge"]).lexicon == p2.lexicon


def test_model_text_round_trip(parser: SemanticParser) -> None:
    trained = parser.with_weights({"attach:high": 0.5, "skip:unknown": -3.0})
    again = SemanticParser.loads(trained.dumps())
    assert again.weights == trained.weights and again.config == trained.config
    assert again.dumps() == trained.dumps()
    sentence = "the drink behind the can which is right of a box"
    assert [p.lf for p in again.parse(sentence)] == [p.lf for p in trained.parse(sentence)]
    # the changed weight changes the ranking: high attachment now wins
    assert again.parse(sentence)[0].lf != parser.parse(sentence)[0].lf


@pytest.mark.parametrize("text, message", [
    ("{not json", "not valid JSON"),
    ('{"format": "other"}', r"kejia\.parser/1"),
    ('{"format": "kejia.parser/1", "lexicon": "x"}', "list of lexicon lines"),
    ('{"format": "kejia.parser/1", "lexicon": [], "config": {"beam": 0}}', "bad weights or config"),
    ('{"format": "kejia.parser/1", "lexicon": [], "config": []}', "'config' must be"),
    ("[" * 100_000, "nested too deeply|not valid JSON"),
])
def test_bad_model_texts_name_the_model(text: str, message: str) -> None:
    with pytest.raises(ModelError, match=message) as info:
        SemanticParser.loads(text, name="m.json")
    assert "m.json" in str(info.value)


def test_lexicon_text_makes_a_parser() -> None:
    lexicon = Lexicon.loads("rule bare_noun: N => NP : lambda f. f\n"
                            "cup := N : lambda x. cup(x)\nthe := NP/N : lambda f. f\n")
    p = SemanticParser(lexicon)
    assert p.parse("the cup")[0].lf == canonical(parse_lf("lambda x. cup(x)"))


# ------------------------------------------------------------------ bounded work
def test_long_input_is_rejected_not_cut(parser: SemanticParser) -> None:
    cfg = parser.config
    with pytest.raises(SentenceTooLongError, match=r"at most 2000 \(ParserConfig.max_chars\)"):
        parser.parse_chart("the drink to the left of a food which is behind the box " * 1000)
    # 26 known words, under max_chars: rejected by name, not parsed in part
    long_text = "the drink to the left of a food which is behind the box " * 2
    with pytest.raises(SentenceTooLongError, match=r"has 26 words the lexicon knows; the "
                                                   r"parser reads at most 24"):
        parser.parse_chart(long_text)
    # unknown words cost no chart work: a long sentence of few known words parses whole
    chatty = "well " * 30 + "the drink to the right of a food"
    best = parser.parse(chatty)[0]
    assert best.complete and "right_rel" in best.lf_text
    result = parser.parse_chart("the drink to the left of a food which is behind the box "
                                "on top of the can")
    n = result.stats.chart_tokens
    assert n <= cfg.max_tokens and not result.stats.truncated
    # one pass or two (skipping), each at most n^3/6 splits x beam^2 x combinators
    assert result.stats.combinations <= 2 * (n ** 3 // 6 + n * n) * cfg.beam ** 2 * 2


def test_beam_bounds_the_items(parser: SemanticParser) -> None:
    small = SemanticParser(parser.lexicon, {}, ParserConfig(beam=2))
    text = "the drink left of the can left of the box left of the food left of the water"
    assert small.parse_chart(text).stats.combinations < parser.parse_chart(text).stats.combinations


_ALPHABET = st.sampled_from(
    list("abcdefghijklmnopqrstuvwxyz   ,.?!'\"()-:;$&|<>`\\{}[]#%^*~\t\n\x00\x1b\u00e9\u4e2d"
         "\U0001f600\u202e"))
_WORDS = st.sampled_from(["the", "drink", "to", "left", "of", "a", "food", "which", "is",
                          "i", "want", "please", "and", "on", "top", "what", ":-", "not",
                          "rm", "-rf", "porridge", "above", "that", "box"])


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.text(_ALPHABET, max_size=300), st.text(max_size=200),
                 st.lists(_WORDS, max_size=40).map(" ".join)))
def test_never_crashes_and_stays_bounded(text: str) -> None:
    parser = SemanticParser.default()
    try:
        result = parser.parse_chart(text, k=3)
    except SentenceTooLongError:
        known = [w for w in tokenize(text) if parser.lexicon.known_word(w)]
        assert len(known) > parser.config.max_tokens or len(text) > parser.config.max_chars
        return
    cfg = parser.config
    n = result.stats.chart_tokens
    assert n <= cfg.max_tokens
    assert result.stats.combinations <= 2 * (n ** 3) * cfg.beam ** 2
    for p in result.parses:
        assert isinstance(p.act, UserAct)
        assert parse_lf(p.lf_text) == p.lf


def test_ten_thousand_characters(parser: SemanticParser) -> None:
    for text in ("x" * 10_000, "the " * 2_500, "\x00" * 10_000, ":- a(X), not b(X). " * 500,
                 "$(rm -rf /); `echo`" * 500, "中文" * 5_000):
        with pytest.raises(SentenceTooLongError, match="characters; the parser reads at most 2000"):
            parser.parse_chart(text)


def test_derivation_names_function_variables(parser: SemanticParser) -> None:
    from pipeline.language import alpha_equal, binder_types, display_lf

    best = parser.parse("I want the drink which is to the left of a food")[0]
    lines = str(best.derivation)
    assert "PP/NP : lambda f. lambda x. exists y. left_rel(x, y) & f(y)" in lines
    assert "S[req]/NP : lambda f. f" in lines
    rel = parse_lf("lambda q. lambda a. exists b. left_rel(a, b) & q(b)")
    assert display_lf(rel) == "lambda f. lambda x. exists y. left_rel(x, y) & f(y)"
    assert alpha_equal(parse_lf(display_lf(rel)), rel)
    assert set(binder_types(rel)) == {"q", "a", "b"}


def test_composition_adds_derivations_not_readings(parser: SemanticParser) -> None:
    composing = SemanticParser(parser.lexicon, {}, ParserConfig(composition=True, beam=50))
    plain = SemanticParser(parser.lexicon, {}, ParserConfig(beam=50))
    for sentence, *_ in CASES[:8]:
        with_b = composing.parse_chart(sentence, k=20)
        without = plain.parse_chart(sentence, k=20)
        assert with_b.parses[0].lf == without.parses[0].lf
        assert {p.lf for p in with_b.parses} >= {p.lf for p in without.parses}
        assert with_b.stats.combinations > without.stats.combinations
