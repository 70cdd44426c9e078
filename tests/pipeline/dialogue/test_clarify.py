"""The dialogue never acts on an incomplete reading: it asks, learns and goes on."""

from __future__ import annotations

import pytest

from pipeline.dialogue import (
    DialogueManager,
    DialogueState,
    FetchGoal,
    RobotAct,
    category_options,
    step,
)
from pipeline.grounding import Grounder
from pipeline.kb import KBObject, KnowledgeBase
from pipeline.language import SemanticParser, SentenceLF, lf_equal, parse_lf


@pytest.fixture()
def manager(table1_kb: KnowledgeBase) -> DialogueManager:
    return DialogueManager(SemanticParser.default(), table1_kb)


def test_unknown_word_is_asked_about_then_learned(manager: DialogueManager) -> None:
    r = manager.turn("I want the beverage behind a can")
    assert r.act is RobotAct.CLARIFY and r.goal is None and r.candidates == frozenset()
    assert r.text == "I don't know 'beverage'. Is it a drink, a food or a snack?"
    assert manager.state.pending is not None and manager.state.pending.word == "beverage"
    r = manager.turn("a drink")
    assert r.text == ("Ok, 'beverage' is a drink. Ok, there are two drinks behind a can on "
                      "the table. Which one do you want?")
    assert r.act is RobotAct.ASK and r.candidates == {2, 4}
    assert r.learned is not None and r.learned.lexicon_line == (
        "beverage := N : lambda x. drink(x)")
    data = r.to_json_dict()["learned"]
    assert data["example"]["sentence"] == "I want the beverage behind a can"
    # the example is a record the dataset takes (a sentence and its gold LF)
    example = SentenceLF.of(data["example"]["sentence"], data["example"]["lf"])
    assert r.learned.example() == example
    assert lf_equal(example.lf, parse_lf(
        "lambda x. exists y. drink(x) & behind_rel(x, y) & can(y)"))
    # used for the rest of the session, without asking again
    r = manager.turn("the beverage to the right of a food")
    assert r.act is RobotAct.CONFIRM and r.goal == FetchGoal(4)
    assert [w.word for w in manager.learned] == ["beverage"]


def test_learning_from_a_sentence_answer(manager: DialogueManager) -> None:
    manager.turn("give me the snackie in front of the amsa")
    r = manager.turn("it is a snack")
    assert r.learned is not None and r.act is RobotAct.CONFIRM and r.goal == FetchGoal(5)


def test_an_answer_that_is_not_a_category_drops_the_question(manager) -> None:
    manager.turn("I want the beverage behind a can")
    r = manager.turn("I want food")  # a new request, not an answer
    assert r.learned is None and manager.state.pending is None
    assert r.act is RobotAct.ASK and r.candidates == {3, 8}
    manager.turn("I want the zorg behind a can")
    assert manager.state.pending is not None
    r = manager.turn("no")
    assert r.learned is None and manager.state.pending is None and r.goal is None
    assert manager.learned == []


def test_words_beyond_the_fragment_are_never_grounded(manager: DialogueManager) -> None:
    manager.turn("I want a drink")
    before = manager.state
    for text in ("the drink which is no bottle", "the tallest drink",
                 "the drink that is neither a bottle nor a can"):
        r = manager.turn(text)
        assert r.act is RobotAct.CLARIFY and r.goal is None, text
        assert "another way" in r.text, text
        assert manager.state.candidates == before.candidates
        assert manager.state.pending is None


def test_negation_is_grounded_as_said(manager: DialogueManager) -> None:
    r = manager.turn("the drink that is not a bottle")
    assert r.act is RobotAct.ASK and set(r.candidates) == {2, 4}  # the ice tea, acid milk
    r = manager.turn("the food which is not below a box")
    assert r.act is RobotAct.CONFIRM and r.goal is not None and r.goal.object_id == 8


def test_step_with_an_incomplete_parse_does_not_ground(table1_kb: KnowledgeBase) -> None:
    parser = SemanticParser.default()
    parse = parser.parse("the drink which is no bottle", k=1)[0]
    assert not parse.complete
    calls: list[object] = []

    def ground(lf):  # type: ignore[no-untyped-def]
        calls.append(lf)
        return Grounder(table1_kb).ground(lf)

    state, r = step(DialogueState(), parse, table1_kb, ground, user_text="x")
    assert calls == [] and r.act is RobotAct.CLARIFY and state.candidates is None


def test_too_long_is_said_and_changes_nothing(manager: DialogueManager) -> None:
    manager.turn("I want food")
    r = manager.turn("the drink to the left of a food " * 5)
    assert r.act is RobotAct.NOT_UNDERSTOOD and "too long" in r.text
    assert manager.state.candidates == {3, 8} and manager.state.turns == 2


def test_options_are_the_primary_categories(table1_kb: KnowledgeBase) -> None:
    assert category_options(table1_kb) == ("drink", "food", "snack")
    assert category_options(table1_kb, 2) == ("drink", "food")
    kb = KnowledgeBase.create([KBObject(1, "mug", ("cup",)), KBObject(2, "pen", ())])
    assert category_options(kb) == ("cup",)
    bare = KnowledgeBase.create([KBObject(1, "pen", ())])
    m = DialogueManager(SemanticParser.default(), bare)
    assert m.turn("the zorg behind a pen").text == "I don't know 'zorg'. What is it?"


def test_table3_still_reaches_the_porridge(manager: DialogueManager) -> None:
    manager.turn("Tell me what objects are on the table?")
    manager.turn("I want food")
    assert manager.turn("The food is below a box").goal == FetchGoal(3)
