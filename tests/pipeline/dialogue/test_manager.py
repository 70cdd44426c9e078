"""The dialogue manager: the paper's Table 3, ambiguity, narrowing, no match, resets."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.dialogue import (
    Answer,
    DialogueManager,
    DialogueState,
    FetchGoal,
    RobotAct,
    combine_queries,
    step,
    yes_no,
)
from pipeline.grounding import Grounder
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import SemanticParser, UserAct, lf_equal, parse_lf


@pytest.fixture(scope="module")
def parser() -> SemanticParser:
    return SemanticParser.default()


@pytest.fixture()
def manager(parser, table1_kb) -> DialogueManager:
    return DialogueManager(parser, table1_kb)


def test_table3_dialogue_runs_to_the_porridge(manager) -> None:
    r1 = manager.turn("Tell me what objects are on the table?")
    assert r1.text == "There are eight objects on the table. Which one do you want?"
    assert r1.act is RobotAct.ASK and r1.user_act is UserAct.QUERY
    assert r1.candidates == set(range(1, 9)) and r1.goal is None
    r2 = manager.turn("I want food")
    assert r2.text.startswith("Ok, there are two kinds of food on the table")
    assert r2.act is RobotAct.ASK and r2.candidates == {3, 8} and r2.goal is None
    r3 = manager.turn("The food is below a box")
    assert r3.user_act is UserAct.INFORM
    assert r3.text == "Ok, you want the porridge. I will fetch it for you."
    assert r3.act is RobotAct.CONFIRM and r3.candidates == {3}
    assert r3.goal == FetchGoal(3)
    assert manager.state.goal == FetchGoal(3) and manager.state.turns == 3
    assert [r.turn for r in manager.history] == [1, 2, 3]


def test_ambiguous_request_counts_with_the_description(manager) -> None:
    r = manager.turn("I want the drink which is to the left of a food")
    assert r.candidates == {1, 6}
    assert r.text == ("Ok, there are two drinks to the left of a food on the table. "
                      "Which one do you want?")


def test_unique_request_confirms_at_once(manager) -> None:
    r = manager.turn("bring me the drink to the right of a food")
    assert r.act is RobotAct.CONFIRM and r.goal == FetchGoal(4)
    assert r.text == "Ok, you want the acid milk. I will fetch it for you."


def test_narrowing_request_intersects(manager) -> None:
    manager.turn("I want a drink")
    r = manager.turn("the one in front of a drink")
    assert r.candidates == {6} and r.goal == FetchGoal(6)
    assert "water" in r.text


def test_narrowing_keeps_asking_while_several_remain(manager) -> None:
    assert manager.turn("give me a drink").candidates == {1, 2, 4, 6}
    r = manager.turn("the drink is behind a snack")
    assert r.candidates == {1, 2, 4} and r.act is RobotAct.ASK
    assert r.text.startswith("Ok, there are three drinks behind a snack")
    r = manager.turn("it is a box")
    assert r.candidates == {2, 4}
    r = manager.turn("the box is above a can")
    assert r.goal == FetchGoal(2)


def test_no_match_says_so_and_keeps_the_state(manager) -> None:
    manager.turn("I want food")
    before = manager.state
    r = manager.turn("The food is on top of a box")
    assert r.act is RobotAct.NO_MATCH and r.goal is None
    assert r.text.startswith("Sorry, there is no food on top of a box on the table.")
    assert manager.state.candidates == before.candidates == {3, 8}
    assert manager.state.query == before.query
    assert manager.turn("the food is below a box").goal == FetchGoal(3)


def test_no_match_of_a_fresh_request(manager) -> None:
    r = manager.turn("I want the snack on top of a drink")
    assert r.act is RobotAct.NO_MATCH and r.candidates == frozenset()
    assert r.text == "Sorry, there is no snack on top of a drink on the table."
    assert manager.state.candidates is None


def test_new_request_that_does_not_overlap_resets(manager) -> None:
    manager.turn("I want food")
    r = manager.turn("I want a snack")
    assert r.candidates == {5, 7}
    assert r.text.startswith("Ok, there are two snacks on the table")
    assert manager.state.query is not None and lf_equal(manager.state.query,
                                                        parse_lf("lambda x. snack(x)"))


def test_request_after_a_confirmed_goal_starts_afresh(manager) -> None:
    manager.turn("I want the drink to the right of a food")  # confirms 4
    r = manager.turn("I want a drink")
    assert r.candidates == {1, 2, 4, 6} and r.goal is None
    assert manager.state.goal is None


def test_unknown_words_are_asked_about_not_skipped(manager) -> None:
    manager.turn("I want food")
    r = manager.turn("I want the blorf food")
    assert r.act is RobotAct.CLARIFY and r.goal is None
    assert r.text == "I don't know 'blorf'. Is it a drink, a food or a snack?"
    assert r.not_understood == ("blorf",)
    assert manager.state.candidates == {3, 8}  # the open candidates are kept


def test_skipped_function_words_are_named(manager) -> None:
    r = manager.turn("I want the food um")
    assert r.not_understood == ("um",)
    assert r.text.startswith('I did not understand the word "um". Ok, there are two kinds')
    assert r.candidates == {3, 8}


def test_nothing_understood_keeps_the_state(manager) -> None:
    manager.turn("I want food")
    before = manager.state.candidates
    r = manager.turn("zzz qqq")
    assert r.act is RobotAct.NOT_UNDERSTOOD
    assert r.text.startswith('Sorry, I did not understand the words "zzz" and "qqq"')
    assert manager.state.candidates == before
    empty = manager.turn("")
    assert empty.act is RobotAct.NOT_UNDERSTOOD and empty.not_understood == ()
    assert manager.state.turns == 3


def test_query_with_one_answer_names_it(manager) -> None:
    r = manager.turn("what is on top of the porridge?")
    assert r.act is RobotAct.ANSWER and r.goal is None and r.candidates == {2}
    assert "the ice tea" in r.text
    assert manager.turn("I want it").goal == FetchGoal(2)


def test_names_outside_the_seed_lexicon_come_from_the_kb(parser) -> None:
    kb = KnowledgeBase.create(
        [KBObject(1, "zebra cola", ("drink", "can")), KBObject(2, "water", ("drink", "bottle"))],
        {Relation.LEFT: [(1, 2)]})
    m = DialogueManager(parser, kb)
    r = m.turn("bring me the zebra cola")
    assert r.goal == FetchGoal(1) and r.text == ("Ok, you want the zebra cola. "
                                                 "I will fetch it for you.")


def test_numbers_beyond_twenty(parser) -> None:
    kb = KnowledgeBase.create([KBObject(i, f"thing{i}", ("box",)) for i in range(1, 24)])
    r = DialogueManager(parser, kb).turn("Tell me what objects are on the table?")
    assert r.text.startswith("There are 23 objects on the table.")
    kb12 = KnowledgeBase.create([KBObject(i, f"thing{i}", ("box",)) for i in range(1, 13)])
    assert DialogueManager(parser, kb12).turn("I want a box").text.startswith(
        "Ok, there are twelve boxes")


def test_step_is_pure(parser, table1_kb) -> None:
    ground = Grounder(table1_kb).ground
    parse = parser.parse("I want food", k=1)[0]
    s0 = DialogueState()
    a = step(s0, parse, table1_kb, ground)
    b = step(s0, parse, table1_kb, ground)
    assert a == b
    assert s0 == DialogueState()
    state, reply = a
    assert state.candidates == {3, 8} and state.turns == 1 and reply.turn == 1


def test_combine_queries() -> None:
    a = parse_lf("lambda x. food(x)")
    b = parse_lf("lambda x. exists y. below_rel(x, y) & box(y)")
    both = combine_queries(a, b)
    assert lf_equal(both, parse_lf("lambda x. exists y. food(x) & below_rel(x, y) & box(y)"))
    assert combine_queries(None, b) == b


def test_reply_json(manager, table1_kb) -> None:
    manager.turn("I want food")
    r = manager.turn("The food is below a box")
    data = r.to_json_dict(table1_kb)
    assert data["goal"] == {"object_id": 3, "name": "porridge"}
    assert data["candidates"] == [3] and data["candidate_names"] == ["porridge"]
    assert data["act"] == "confirm" and data["user_act"] == "inform"
    assert data["turn"] == 2 and data["user"] == "The food is below a box"


def test_reset(manager) -> None:
    manager.turn("I want food")
    manager.reset()
    assert manager.state == DialogueState() and manager.history == []


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(
    st.text(max_size=60),
    st.sampled_from(["I want food", "The food is below a box", "the drink left of a can",
                     "what is on the table?", "give me the water", "it", ":- not a(X).",
                     "$(rm -rf /)", "the \x00 food", "ÜBER drink", "", "I want it"]),
), max_size=6))
def test_never_crashes_and_keeps_a_consistent_state(parser, table1_kb, turns) -> None:
    m = DialogueManager(parser, table1_kb)
    for i, text in enumerate(turns, start=1):
        r = m.turn(text)
        assert isinstance(r.text, str) and r.text
        assert r.turn == i == m.state.turns
        assert r.candidates <= set(table1_kb.ids)
        if r.goal is not None:
            assert r.act is RobotAct.CONFIRM and r.candidates == {r.goal.object_id}
        if r.act is RobotAct.ASK:
            assert len(r.candidates) > 1


def test_long_input_is_bounded(manager) -> None:
    r = manager.turn("food " * 3000)
    assert r.text


def test_low_asr_confidence_asks_to_repeat(parser, table1_kb) -> None:
    m = DialogueManager(parser, table1_kb, min_confidence=0.5)
    m.turn("I want food", confidence=0.9)
    r = m.turn("The food is below a box", confidence=0.3)
    assert r.act is RobotAct.NOT_UNDERSTOOD and r.goal is None
    assert r.text == "Sorry, I did not catch that. Could you say it again?"
    assert m.state.candidates == {3, 8}
    assert m.turn("The food is below a box", confidence=0.89).goal == FetchGoal(3)


def test_partly_understood_single_candidate_is_checked_first(manager) -> None:
    # only function words skipped ("um"): one candidate is checked, not fetched at once
    r = manager.turn("I want the um drink to the right of a food")
    assert r.act is RobotAct.CHECK and r.candidates == {4} and r.goal is None
    assert r.text == 'I did not understand the word "um". Do you want the acid milk?'
    r = manager.turn("yes please")
    assert r.act is RobotAct.CONFIRM and r.goal == FetchGoal(4)


def test_yes_after_a_single_answer_confirms_and_no_drops_it(manager) -> None:
    manager.turn("which drink is on the right of a food?")
    assert manager.turn("yes").goal == FetchGoal(4)
    manager.turn("which drink is on the right of a food?")
    r = manager.turn("no, not that one")
    assert r.goal is None and r.text == "Ok. Which object do you want?"
    assert manager.state.candidates is None


def test_yes_with_several_candidates_asks_again(manager) -> None:
    manager.turn("I want food")
    r = manager.turn("ok")
    assert r.act is RobotAct.ASK and r.candidates == {3, 8} and r.goal is None
    assert r.text.startswith("Ok, there are two kinds of food")


YES, NO = Answer.YES, Answer.NO


@pytest.mark.parametrize(("text", "answer"), [
    ("yes", YES), ("Yes, please.", YES), ("ok", YES), ("yes I do", YES),
    ("no", NO), ("nope", NO), ("No, not that one", NO), ("no thanks", NO),
    ("I want food", None), ("yes the food below a box", None), ("", None), ("it", None),
    ("not the porridge", None),
])
def test_yes_no(text: str, answer) -> None:
    assert yes_no(text) is answer


def test_small_candidate_sets_can_be_listed_by_name(parser, table1_kb) -> None:
    from pipeline.dialogue import ReplyTemplates

    m = DialogueManager(parser, table1_kb, templates=ReplyTemplates(list_up_to=3))
    r = m.turn("I want food")
    assert r.text == ("Ok, there are two kinds of food on the table: the porridge and the "
                      "mushroom sauce. Which one do you want?")
    r = m.turn("Tell me what objects are on the table?")
    assert r.text == "There are eight objects on the table. Which one do you want?"
    r = m.turn("give me a can")
    assert "the porridge, the barbecue chip and the mushroom sauce" in r.text
