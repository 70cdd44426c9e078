"""The architecture test: simulated users, their recogniser, dialogues, hand-overs."""

from __future__ import annotations

import random
from types import MappingProxyType

import pytest

from annotate.architecture import (
    ArchitectureConfig,
    ArchitectureError,
    RobotView,
    execute_fetch,
    run_architecture,
)
from annotate.users import DEFAULT_USERS, AsrModel, UserError, hear, synonym_category
from pipeline.language import SemanticParser
from replay.scenes import scene_kb
from sim import load_scene


def test_a_perfect_recogniser_hears_every_word() -> None:
    asr = AsrModel(word_error_rate=0.0, confidence_sd=0.0, confidence_mean=0.9)
    heard = hear("I want the food", asr, ["drink"], random.Random(1))
    assert (heard.text, heard.errors, heard.confidence) == ("I want the food", 0, 0.9)


def test_misheard_words_are_dropped_or_replaced_and_lower_the_confidence() -> None:
    words = ["the", "drink", "to", "the", "left", "of", "a", "food"]
    asr = AsrModel(word_error_rate=1.0, drop_share=0.0, confidence_sd=0.0,
                   confidence_mean=0.9)
    heard = hear(" ".join(words), asr, ["box", "can"], random.Random(2))
    assert heard.errors == len(words)
    assert set(heard.text.split()) <= {"box", "can"}
    assert heard.confidence == 0.0  # 0.9 - 1.0 * (all words wrong), clipped
    dropped = hear(" ".join(words), AsrModel(word_error_rate=1.0, drop_share=1.0),
                   ["box"], random.Random(3))
    assert len(dropped.text.split()) == 1  # a recogniser returns something
    again = hear(" ".join(words), asr, ["box", "can"], random.Random(2))
    assert again == heard  # seeded


@pytest.mark.parametrize("field", ["word_error_rate", "drop_share", "confidence_mean"])
def test_recogniser_rates_are_checked(field: str) -> None:
    with pytest.raises(UserError, match=field):
        AsrModel(**{field: 1.5})


def test_synonyms_stand_for_their_category() -> None:
    assert synonym_category("beverage") == "drink"
    assert synonym_category("tin") == "can"
    assert synonym_category("drink") is None


def test_three_users_with_different_styles() -> None:
    assert len(DEFAULT_USERS) == 3
    assert len({u.opening for u in DEFAULT_USERS}) == 3
    assert len({u.asr.word_error_rate for u in DEFAULT_USERS}) == 3


def test_configuration_is_checked() -> None:
    with pytest.raises(ArchitectureError, match="KB source"):
        ArchitectureConfig(kb_source="oracle")
    with pytest.raises(ArchitectureError, match="min_objects"):
        ArchitectureConfig(min_objects=5, max_objects=4)


def test_the_confirmed_object_is_handed_over_in_the_simulator() -> None:
    scene = load_scene("table1")
    kb = scene_kb(scene)
    view = RobotView(kb, MappingProxyType({i: i for i in kb.ids}))
    fetch = execute_fetch(scene, view, 3)  # porridge, under the ice tea
    assert fetch.failure == "" and fetch.handed == 3
    assert fetch.plan is not None and "give(3," in fetch.plan


def test_a_wrong_pairing_hands_over_another_object() -> None:
    scene = load_scene("table1")
    kb = scene_kb(scene)
    # the robot's 5 and 6 are the scene's 6 and 5: it fetches its "5" and hands over 6
    swapped = {i: {5: 6, 6: 5}.get(i, i) for i in kb.ids}
    fetch = execute_fetch(scene, RobotView(kb, MappingProxyType(swapped)), 5)
    assert fetch.handed == 6
    missing = {i: i for i in kb.ids if i != 2}  # 2 (on top of 3) was never paired
    lost = execute_fetch(scene, RobotView(kb, MappingProxyType(missing)), 3)
    assert lost.handed is None and "no object of the scene" in lost.failure


def test_a_dialogue_fetches_what_the_user_meant() -> None:
    cfg = ArchitectureConfig(users=DEFAULT_USERS[:1], dialogues=2, kb_source="ground-truth",
                             seed=0)
    result = run_architecture(cfg, SemanticParser.default())
    (user,) = result.users
    assert user.total_groups == 2
    for d in user.dialogues:
        assert d.turns and d.turns[0].query
        if d.correct:
            assert d.handed == d.target == d.confirmed and d.plan
        else:
            assert d.reason
    assert user.total_queries == sum(1 for d in user.dialogues for t in d.turns if t.query)
    assert 0 <= user.correct_queries <= user.total_queries
    assert result.correct_groups == user.correct_groups >= 1
    again = run_architecture(cfg, SemanticParser.default())
    assert again == result  # seeded: the same dialogues


def test_one_turn_is_not_enough_for_an_ambiguous_request() -> None:
    cfg = ArchitectureConfig(users=DEFAULT_USERS[:1], dialogues=2, kb_source="ground-truth",
                             max_turns=1)
    result = run_architecture(cfg, SemanticParser.default())
    asked = [d for d in result.users[0].dialogues if d.turns[0].act == "ask"]
    assert asked  # user 1 opens with a bare request ("I want a can"): several candidates
    for d in asked:
        assert len(d.turns) == 1
        assert not d.correct and d.reason == "no object confirmed in 1 turn"
