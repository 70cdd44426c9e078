from __future__ import annotations

import pytest

from pipeline.kb import KnowledgeBase
from pipeline.planning import (
    Goal,
    InvalidPlanError,
    Plan,
    apply_plan,
    check_plan,
    find_violation,
)


def _plan(pairs: list[tuple[str, int]], target: int = 3, goal: Goal = Goal.HOLD) -> Plan:
    return Plan.of(pairs, target, goal)


PAPER = [("grasp", 6), ("putdown", 6), ("grasp", 7), ("putdown", 7), ("grasp", 2),
         ("putdown", 2), ("grasp", 3)]


def test_the_papers_plan_is_valid(table1_kb: KnowledgeBase) -> None:
    plan = _plan(PAPER)
    assert find_violation(table1_kb, plan) is None
    check_plan(table1_kb, plan)
    states = apply_plan(table1_kb, plan)
    assert len(states) == 8
    final = states[-1]
    assert final.holding == 3
    assert not any(x == 3 for x, _ in final.behind) and not any(y == 3 for _, y in final.above)
    # 4 is still behind 7? no: 7 was grasped, so behind(4, 7) ended; behind(4, 8) remains
    assert (4, 8) in final.behind and (4, 7) not in final.behind


@pytest.mark.parametrize(("pairs", "index", "precondition", "words"), [
    ([("grasp", 3)], 0, "nothing-on-top", "2 is on 3"),
    ([("grasp", 2)], 0, "nothing-in-front", "6, 7 are in front of 2"),
    ([("grasp", 6), ("grasp", 7)], 1, "hand-empty", "already holds 6"),
    ([("putdown", 6)], 0, "holding", "holds nothing, not 6"),
    ([("grasp", 6), ("putdown", 7)], 1, "holding", "holds 6, not 7"),
    ([("grasp", 42)], 0, "exists", "no object 42"),
    ([("grasp", 6), ("give", 6)], 1, "is-target", "only the target 3"),
    (PAPER[:6], 6, "goal", "does not hold the target 3"),
])
def test_first_violation_is_reported(table1_kb: KnowledgeBase, pairs: list[tuple[str, int]],
                                     index: int, precondition: str, words: str) -> None:
    bad = find_violation(table1_kb, _plan(pairs))
    assert bad is not None
    assert (bad.index, bad.precondition) == (index, precondition)
    assert words in bad.reason
    with pytest.raises(InvalidPlanError, match=precondition):
        check_plan(table1_kb, _plan(pairs))


def test_give_goal_needs_the_hand_over(table1_kb: KnowledgeBase) -> None:
    unreached = find_violation(table1_kb, _plan(PAPER, goal=Goal.GIVE))
    assert unreached is not None and unreached.precondition == "goal"
    assert find_violation(table1_kb, _plan([*PAPER, ("give", 3)], goal=Goal.GIVE)) is None
    # a handed-over object cannot be grasped again
    bad = find_violation(table1_kb, _plan([*PAPER, ("give", 3), ("grasp", 3)], goal=Goal.GIVE))
    assert bad is not None and (bad.index, bad.precondition) == (8, "on-table")


def test_regrasping_a_moved_object_is_legal_but_not_needed(table1_kb: KnowledgeBase) -> None:
    longer = _plan([*PAPER[:2], ("grasp", 6), ("putdown", 6), *PAPER[2:]], target=3)
    check_plan(table1_kb, longer)  # valid, two steps longer than needed
    early = _plan([("grasp", 6), ("putdown", 6), ("grasp", 2)], target=3)
    bad = find_violation(table1_kb, early)
    assert bad is not None and bad.precondition == "nothing-in-front" and "7 is" in bad.reason


def test_unknown_target_is_reported(table1_kb: KnowledgeBase) -> None:
    bad = find_violation(table1_kb, _plan([], target=99))
    assert bad is not None and bad.precondition == "exists"
