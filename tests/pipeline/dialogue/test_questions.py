"""Issue 13 B in the dialogue: counting, yes/no questions, several referents, undecided sets.

Expected sets are written by hand from the Table 1 KB (recordings/table1_kb.json).
"""

from __future__ import annotations

import pytest

from pipeline.dialogue import DialogueManager, FetchGoal, RobotAct
from pipeline.kb import KnowledgeBase
from pipeline.language import SemanticParser, UserAct


@pytest.fixture()
def manager(table1_kb: KnowledgeBase) -> DialogueManager:
    return DialogueManager(SemanticParser.default(), table1_kb)


def test_how_many_is_answered_with_the_number(manager: DialogueManager) -> None:
    # drinks behind a can (3, 7, 8): the ice tea 2 and the acid milk 4
    r = manager.turn("how many drinks are behind the can?")
    assert r.user_act is UserAct.COUNT and r.act is RobotAct.ANSWER
    assert r.text == "There are two drinks behind a can on the table."
    assert set(r.candidates) == {2, 4} and r.goal is None
    r = manager.turn("how many boxes are under a can?")
    assert r.text == "There are no boxes below a can on the table."
    assert set(r.candidates) == {2, 4}  # nothing matched: the open candidates are kept


def test_yes_no_questions(manager: DialogueManager) -> None:
    r = manager.turn("is there a food under a box?")  # the porridge 3, under the ice tea
    assert r.user_act is UserAct.YESNO and r.act is RobotAct.ANSWER
    assert r.text.startswith("Yes,") and "porridge" in r.text and r.goal is None
    r = manager.turn("yes")
    assert r.act is RobotAct.CONFIRM and r.goal == FetchGoal(3)
    r = manager.turn("is there a drink under a box?")
    assert r.act is RobotAct.ANSWER and r.text.startswith("No,") and r.goal is None
    r = manager.turn("are there any drinks behind the can?")
    assert r.act is RobotAct.ASK and r.text.startswith("Yes,") and set(r.candidates) == {2, 4}


def test_all_the_drinks_are_fetched_in_turn(manager: DialogueManager) -> None:
    r = manager.turn("bring me all the drinks behind the can")
    assert r.act is RobotAct.CONFIRM
    assert r.goals == (FetchGoal(2), FetchGoal(4)) and r.goal == FetchGoal(2)
    assert "ice tea and the acid milk" in r.text
    assert r.to_json_dict(manager.kb)["goals"] == [2, 4]
    # without "all" the same set is a question
    r = manager.turn("bring me the drinks behind the can")
    assert r.act is RobotAct.ASK and r.goals == ()


@pytest.mark.parametrize("text, possible", [
    ("the leftmost drink", {1, 6}),              # nothing orders the amsa and the water
    ("the snack closest to the water", {5, 7}),  # the pretz left of it, the chip right
    ("the can next to the water", {3, 7}),       # no positions: 8 is ruled out by 7
    ("the second bottle from the left", {1, 6}),
    ("the highest box", {2, 4, 5}),
])
def test_undecided_sets_are_asked_about(manager: DialogueManager, text: str,
                                        possible: set[int]) -> None:
    r = manager.turn(text)
    assert r.act is RobotAct.ASK and r.goal is None and set(r.candidates) == possible
    assert r.text.startswith("I cannot tell for sure:")


def test_an_undecided_single_object_is_checked_not_fetched(manager: DialogueManager) -> None:
    manager.turn("I want a snack")  # the pretz 5 and the barbecue chip 7
    r = manager.turn("the one closest to the water which is left of the mushroom sauce")
    # the snacks left of the mushroom sauce 8: 5 and 7; closest to the water: undecided
    assert r.goal is None and r.act in (RobotAct.ASK, RobotAct.CHECK)


@pytest.mark.parametrize("text, target", [
    ("the bottle between the pretz and the barbecue chip", 6),
    ("the box that the water is in front of", 2),
    ("the food which is not below a box", 8),
    ("the rightmost snack", 7),
])
def test_decided_sets_confirm(manager: DialogueManager, text: str, target: int) -> None:
    r = manager.turn(text)
    assert r.act is RobotAct.CONFIRM and r.goal == FetchGoal(target), r.text


def test_coordination_narrows(manager: DialogueManager) -> None:
    r = manager.turn("I want a drink or a snack")
    assert r.act is RobotAct.ASK and set(r.candidates) == {1, 2, 4, 5, 6, 7}
    r = manager.turn("it is left of the food and behind the snack")
    assert r.act is RobotAct.CONFIRM and r.goal == FetchGoal(1)


def test_replies_describe_negation_and_between(manager: DialogueManager) -> None:
    r = manager.turn("which drinks are not bottles?")
    assert r.text.startswith("There are two drinks other than bottles on the table.")
    r = manager.turn("is there a bottle between the pretz and the barbecue chip?")
    assert "one bottle between the pretz and the barbecue chip" in r.text and "water" in r.text
    manager.reset()
    r = manager.turn("the drink which is not behind the box")
    assert "three drinks not behind a box" in r.text
