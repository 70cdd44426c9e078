"""Learning: GENLEX induction, perceptron ranking, held-out phrasings, determinism."""

from __future__ import annotations

import json
import re

import pytest

from pipeline.kb import KnowledgeBase
from pipeline.language import (
    SemanticParser,
    SentenceLF,
    TrainConfig,
    canonical,
    evaluate,
    genlex,
    parse_lf,
    train,
)


def _lf(text: str):
    return canonical(parse_lf(text))


def test_genlex_proposes_templates_over_unknown_words() -> None:
    parser = SemanticParser.default()
    gold = parse_lf("lambda x. exists y. drink(x) & left_rel(x, y) & box(y)")
    cands = genlex("the beverage left of the box", gold, parser)
    keys = {c.key for c in cands}
    assert "beverage := N : lambda x. drink(x)" in keys
    assert "beverage := N : lambda x. box(x)" in keys
    assert all("beverage" in c.words for c in cands)
    assert genlex("the drink left of the box", gold, parser) == []  # nothing unknown


def test_learns_new_words_and_multiword_relations() -> None:
    train_set = [
        SentenceLF.of("the beverage", "lambda x. drink(x)"),
        SentenceLF.of("bring me a beverage behind the porridge",
                   "lambda x. exists y. drink(x) & behind_rel(x, y) & porridge(y)"),
        SentenceLF.of("the can to the left hand side of the box",
                   "lambda x. exists y. can(x) & left_rel(x, y) & box(y)"),
        SentenceLF.of("I want the amsa to the left hand side of a food",
                   "lambda x. exists y. amsa(x) & left_rel(x, y) & food(y)"),
    ]
    seed = SemanticParser.default()
    report = train(train_set, seed, TrainConfig(epochs=3))
    assert "beverage := N : lambda x. drink(x)" in report.induced
    assert ("to the left hand side of := PP/NP : lambda g. lambda x. exists y. "
            "left_rel(x, y) & g(y)") in report.induced
    unseen = [
        SentenceLF.of("give me the beverages to the left hand side of the water",
                   "lambda x. exists y. drink(x) & left_rel(x, y) & water(y)"),
        SentenceLF.of("the snack which is to the left hand side of a beverage",
                   "lambda x. exists y. snack(x) & left_rel(x, y) & drink(y)"),
    ]
    assert evaluate(seed, unseen).correct == 0
    assert evaluate(report.parser, unseen).correct == 2


def test_perceptron_repairs_a_bad_ranking() -> None:
    # a model that prefers high attachment; the data says low attachment
    bad = SemanticParser.default().with_weights({"attach:high": 1.0})
    pairs = [
        ("the drink behind the can which is right of a box",
         "lambda x. exists y. exists z. drink(x) & behind_rel(x, y) & can(y) "
         "& right_rel(y, z) & box(z)"),
        ("the snack left of the bottle that is in front of the amsa",
         "lambda x. exists y. exists z. snack(x) & left_rel(x, y) & bottle(y) "
         "& front_rel(y, z) & amsa(z)"),
    ]
    examples = [SentenceLF.of(s, lf) for s, lf in pairs]
    held_out = SentenceLF.of("the can above the box which is behind a drink",
                          "lambda x. exists y. exists z. can(x) & above_rel(x, y) & box(y) "
                          "& behind_rel(y, z) & drink(z)")
    assert evaluate(bad, [*examples, held_out]).correct == 0
    report = train(examples, bad, TrainConfig(epochs=5, genlex=False))
    assert report.epochs[0][1] > 0 and report.epochs[-1][1] == 0
    assert report.parser.weight("attach:high") < 1.0
    assert evaluate(report.parser, [held_out]).correct == 1


def _paraphrased_splits(kb: KnowledgeBase) -> tuple[list[SentenceLF], list[SentenceLF]]:
    from annotate.generate import GeneratorConfig, generate_scene_examples

    subs = [(r"\bdrinks\b", "beverages"), (r"\bdrink\b", "beverage"), (r"\bbox\b", "carton"),
            (r"\bto the left of\b", "to the left hand side of"),
            (r"\bbehind\b", "at the rear of")]

    def vary(text: str) -> str:
        for a, b in subs:
            text = re.sub(a, b, text, flags=re.IGNORECASE)
        return text

    config = GeneratorConfig(descriptions_per_object=3, paraphrases=2,
                             holdout=("family=relative-verb", "family=relative-which"))
    records = generate_scene_examples(kb, "table1", seed=5, config=config)
    tr = [SentenceLF.of(vary(r.sentence), r.lf, r.family) for r in records if r.split == "train"]
    te = [SentenceLF.of(vary(r.sentence), r.lf, r.family) for r in records if r.split == "test"]
    return tr, te


def test_held_out_phrasing_families(table1_kb: KnowledgeBase) -> None:
    tr, te = _paraphrased_splits(table1_kb)
    assert tr and te
    assert not {e.family for e in tr} & {e.family for e in te}  # families held out whole
    seed = SemanticParser.default()
    before = evaluate(seed, te)
    report = train(tr, seed, TrainConfig(epochs=3))
    after = evaluate(report.parser, te)
    assert after.accuracy >= 0.9
    assert after.accuracy > before.accuracy + 0.3


def test_training_is_deterministic_and_the_model_reloads() -> None:
    data = [SentenceLF.of("the beverage", "lambda x. drink(x)"),
            SentenceLF.of("a carton left of the beverage",
                          "lambda x. exists y. box(x) & left_rel(x, y) & drink(y)")]
    a = train(data, config=TrainConfig(epochs=2, seed=3)).parser
    b = train(data, config=TrainConfig(epochs=2, seed=3)).parser
    assert json.dumps(a.to_json_dict()) == json.dumps(b.to_json_dict())
    assert a.dumps() == b.dumps()
    loaded = SemanticParser.loads(a.dumps())
    assert loaded.parse("the carton")[0].lf == _lf("lambda x. box(x)")


@pytest.mark.parametrize("sentence", ["", "zzz qqq"])
def test_training_tolerates_unparseable_examples(sentence: str) -> None:
    # issue 15: this test asserted only `lexicon is not None`
    report = train([SentenceLF.of(sentence, "lambda x. drink(x)")], config=TrainConfig(epochs=1))
    assert report.parser.parse("the drink")[0].lf == _lf("lambda x. drink(x)")  # seed intact
    if not sentence:  # nothing to learn from: the seed lexicon, unchanged
        assert report.induced == ()
        assert report.parser.lexicon.dumps() == SemanticParser.default().lexicon.dumps()
    else:  # unknown words: GENLEX pairs them with the logical form, and it parses
        # (short entries first: "qqq" the noun, "zzz" a determiner before it)
        assert report.induced == ("qqq := N : lambda x. drink(x)", "zzz := NP/N : lambda f. f")
        assert report.parser.parse(sentence)[0].lf == _lf("lambda x. drink(x)")
        assert report.parser.parse("the qqq")[0].lf == _lf("lambda x. drink(x)")


def test_the_perceptron_stops_when_no_mistake_can_be_corrected() -> None:
    # the seed cannot derive this gold LF: a mistake with nothing to update towards
    wrong = [SentenceLF.of("the drink", "lambda x. box(x)")]
    report = train(wrong, config=TrainConfig(epochs=5, genlex=False))
    assert report.epochs == ((1, 1, 1),)
    assert report.parser.weights == SemanticParser.default().weights
