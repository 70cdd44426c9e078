"""The WEG example generator: determinism, correct gold groundings, template variety."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from annotate.dataset import read_jsonl, write_jsonl
from annotate.generate import (
    DEFAULT_HOLDOUT,
    FAMILIES,
    FRAMES,
    NOUN_SYNONYMS,
    RELATION_PHRASES,
    Constraint,
    Description,
    GeneratorConfig,
    GeneratorError,
    Noun,
    denotation,
    description_lf,
    generate_examples,
    generate_scene_examples,
)
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import (
    And,
    Exists,
    Lambda,
    Pred,
    Term,
    format_lf,
    parse_lf,
    predicate_name,
)
from tests.annotate.kbs import random_kb


# An evaluator independent of both the generator and pipeline.grounding: it tries every
# assignment of objects to the variables (exponential, fine for tests).
def _holds(t: Term, env: dict[str, int], kb: KnowledgeBase) -> bool:
    if isinstance(t, Pred):
        values = [env[a.name] for a in t.args]  # type: ignore[union-attr]
        if len(values) == 2:
            return (values[0], values[1]) in kb.pairs(Relation.from_predicate(t.name))
        o = kb.object(values[0])
        return (t.name in o.categories or t.name == predicate_name(o.name)
                or t.name in ("object", "thing"))
    if isinstance(t, And):
        return all(_holds(c, env, kb) for c in t.conjuncts)
    if isinstance(t, Exists):
        return any(_holds(t.body, {**env, t.var: i}, kb) for i in kb.ids)
    raise TypeError(f"unexpected term {t!r}")


def brute_force(lf: Term, kb: KnowledgeBase) -> frozenset[int]:
    assert isinstance(lf, Lambda)
    return frozenset(i for i in kb.ids if _holds(lf.body, {lf.var: i}, kb))


def _scenes(n: int, base: int = 0) -> list[tuple[str, KnowledgeBase]]:
    return [(f"rand-{base + i}", random_kb(base + i, 6 + (i % 5))) for i in range(n)]


def test_lf_of_a_description() -> None:
    d = Description(Noun("drink"), (Constraint(Relation.LEFT, Description(Noun("food"))),))
    assert format_lf(description_lf(d)) == "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"
    nested = Description(Noun("can"), (Constraint(Relation.BELOW, Description(
        Noun("ice tea", True), (Constraint(Relation.RIGHT, Description(Noun("amsa", True))),))),))
    assert format_lf(description_lf(nested)) == (
        "lambda x. exists y. exists z. can(x) & below_rel(x, y) & ice_tea(y) & "
        "right_rel(y, z) & amsa(z)")


def test_paper_descriptions_on_table1(table1_kb) -> None:
    right_of_food = Description(Noun("drink"), (Constraint(Relation.RIGHT,
                                                           Description(Noun("food"))),))
    assert denotation(right_of_food, table1_kb) == {4}
    left_of_drink = Description(Noun("food"), (Constraint(Relation.LEFT,
                                                          Description(Noun("drink"))),))
    assert denotation(left_of_drink, table1_kb) == {3}
    assert denotation(Description(Noun("object")), table1_kb) == set(range(1, 9))


def test_gold_groundings_match_an_independent_evaluation() -> None:
    examples = list(generate_examples(_scenes(6), seed=1, grounder=brute_force))
    assert examples
    for ex in examples:
        assert ex.kb is not None
        assert set(ex.grounding) == brute_force(parse_lf(ex.lf), ex.kb), ex
        assert ex.grounding, "every generated description denotes at least one object"


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 14))
def test_denotation_equals_brute_force_on_random_kbs(seed: int, n: int) -> None:
    kb = random_kb(seed, n)
    for ex in generate_scene_examples(kb, "s", seed, grounder=brute_force):
        assert set(ex.grounding) == brute_force(parse_lf(ex.lf), kb)


def test_default_grounder_is_pipeline_grounding(table1_kb) -> None:
    pytest.importorskip("pipeline.grounding")
    examples = generate_scene_examples(table1_kb, "table1", seed=3)
    for ex in examples:
        assert set(ex.grounding) == brute_force(parse_lf(ex.lf), table1_kb), ex


def test_same_seed_same_examples_other_seed_other_examples() -> None:
    a = list(generate_examples(_scenes(3), seed=7, grounder=brute_force))
    b = list(generate_examples(_scenes(3), seed=7, grounder=brute_force))
    c = list(generate_examples(_scenes(3), seed=8, grounder=brute_force))
    assert a == b
    assert [e.sentence for e in a] != [e.sentence for e in c]


def test_disagreeing_grounder_is_refused(table1_kb) -> None:
    with pytest.raises(GeneratorError, match="disagree"):
        generate_scene_examples(table1_kb, "t", grounder=lambda lf, kb: frozenset())


def test_every_family_frame_and_relation_phrase_occurs() -> None:
    examples = list(generate_examples(_scenes(30), seed=0, grounder=brute_force))
    tags = Counter(t for e in examples for t in e.tags)
    for family in FAMILIES:
        assert tags[f"family={family}"] > 0, family
    for frame, _ in FRAMES:
        assert tags[f"frame={frame}"] > 0, frame
    for phrases in RELATION_PHRASES.values():
        for tag, _ in phrases:
            assert tags[f"rel={tag}"] > 0, tag
    for options in NOUN_SYNONYMS.values():
        for one, _ in options:
            assert tags[f"noun={one.replace(' ', '-')}"] > 0, one
    for shape in ("bare", "one", "conj", "nested"):
        assert tags[f"shape={shape}"] > 0, shape
    assert tags["number=plural"] > 0 and tags["head=name"] > 0
    assert {e.act for e in examples} == {"request", "inform", "query"}


def test_sentences_read_as_their_templates() -> None:
    examples = list(generate_examples(_scenes(10), seed=2, grounder=brute_force))
    for ex in examples:
        text = ex.sentence.lower()
        assert "  " not in text and text == text.strip()
        if "number=plural" in ex.tags and ex.family in ("inform", "relative-which"):
            assert " are " in f" {text} "
        for tag in ex.tags:
            key, _, value = tag.partition("=")
            if key == "rel":
                phrase = next(p for ps in RELATION_PHRASES.values() for t, p in ps
                              if t == value)
                assert phrase in text, (phrase, ex.sentence)
            if key == "noun":
                assert value.replace("-", " ") in text, (value, ex.sentence)
        if ex.family == "inform":
            assert ex.act == "inform" and text.startswith("the ")
        if ex.family == "query":
            assert ex.act == "query"


def test_ids_and_sentences_unique_and_dataset_round_trips(tmp_path: Path) -> None:
    examples = list(generate_examples(_scenes(4), seed=5, grounder=brute_force))
    assert len({e.id for e in examples}) == len(examples)
    by_scene: dict[str, set[str]] = {}
    for e in examples:
        seen = by_scene.setdefault(e.scene_id, set())
        assert e.sentence.lower() not in seen
        seen.add(e.sentence.lower())
    write_jsonl(tmp_path / "d.jsonl", examples)
    assert read_jsonl(tmp_path / "d.jsonl") == examples


def test_holdout_assigns_whole_phrasings_to_test() -> None:
    examples = list(generate_examples(_scenes(10), seed=4, grounder=brute_force))
    train = [e for e in examples if e.split == "train"]
    test = [e for e in examples if e.split == "test"]
    assert train and test and len(train) + len(test) == len(examples)
    held = {p.removeprefix("family=") for p in DEFAULT_HOLDOUT if p.startswith("family=")}
    assert not any(e.family in held for e in train)
    train_tags = {t for e in train for t in e.tags}
    assert not train_tags & set(DEFAULT_HOLDOUT)
    custom = GeneratorConfig(holdout=("family=inform",))
    ex2 = list(generate_examples(_scenes(3), seed=4, config=custom, grounder=brute_force))
    assert all((e.split == "test") == (e.family == "inform") for e in ex2)
    none = GeneratorConfig(holdout=None)
    assert all(e.split is None for e in generate_examples(_scenes(2), config=none,
                                                          grounder=brute_force))


def test_config_controls_amount_and_shapes(table1_kb) -> None:
    small = GeneratorConfig(descriptions_per_object=1, paraphrases=1,
                            shapes={"one": 1.0})
    examples = generate_scene_examples(table1_kb, "t", config=small, grounder=brute_force)
    assert 1 <= len(examples) <= len(table1_kb.objects)
    assert all("shape=one" in e.tags for e in examples)
    no_kb = generate_scene_examples(table1_kb, "t", config=small, grounder=brute_force,
                                    inline_kb=False)
    assert all(e.kb is None for e in no_kb)


@pytest.mark.parametrize("kwargs", [
    {"paraphrases": 0}, {"shapes": {"triple": 1.0}}, {"shapes": {"one": 0.0}},
    {"families": ("poetry",)},
])
def test_bad_config_is_rejected(kwargs) -> None:
    with pytest.raises(GeneratorError):
        GeneratorConfig(**kwargs)


def test_unusual_kb_vocabulary_is_written_as_english() -> None:
    from pipeline.kb import KBObject

    kb = KnowledgeBase.create(
        [KBObject(1, "Coke Zero", ("soft_drink", "can")), KBObject(2, "sponge", ("tool",)),
         KBObject(3, "water", ("soft_drink", "bottle"))],
        {Relation.LEFT: [(1, 2), (2, 3), (1, 3)]})
    examples = generate_scene_examples(kb, "odd", seed=1, grounder=brute_force)
    assert examples
    for ex in examples:
        assert "soft_drink" not in ex.sentence
        assert set(ex.grounding) == brute_force(parse_lf(ex.lf), kb)
    assert any("soft drink" in ex.sentence.lower() for ex in examples)
    assert any("Coke Zero" in ex.sentence for ex in examples)
