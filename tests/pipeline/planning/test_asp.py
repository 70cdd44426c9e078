from __future__ import annotations

import pytest

from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.planning import (
    AspPlanner,
    BlockingCycleError,
    Goal,
    HorizonLimitError,
    PlannerConfig,
    PlanningError,
    UnknownTargetError,
    check_plan,
    make_planner,
    plan,
)
from tests.pipeline.planning.synthetic import kb_from_blocks, random_scene, wide_scene

PAPER = "grasp(6,0), putdown(6,1), grasp(7,2), putdown(7,3), grasp(2,4), putdown(2,5), grasp(3,6)"


def test_table1_target_3_is_the_papers_seven_steps(table1_kb: KnowledgeBase) -> None:
    result = plan(table1_kb, 3)
    assert len(result) == 7
    assert str(result) == PAPER
    assert set(result.moved) == {2, 6, 7}
    assert result.steps[-1].action.value == "grasp" and result.steps[-1].object_id == 3
    check_plan(table1_kb, result)
    stats = result.stats
    assert stats is not None
    assert (stats.planner, stats.horizon, stats.lower_bound, stats.movable) == ("asp", 7, 7, 4)
    assert stats.solver_calls == 1 and stats.models == 1
    # issue 15: this asserted only `atoms > 0 and rules > 0`. The ground program's size is
    # deterministic, and grows with the horizon and the objects that may move
    again = plan(table1_kb, 3).stats
    assert again is not None and (again.atoms, again.rules) == (stats.atoms, stats.rules)
    free = plan(table1_kb, 5).stats  # nothing on or in front of 5: one step, one object
    assert free is not None and (free.horizon, free.movable) == (1, 1)
    assert 0 < free.atoms < stats.atoms and 0 < free.rules < stats.rules


def test_table1_hand_over_ends_with_give_3_7(table1_kb: KnowledgeBase) -> None:
    result = plan(table1_kb, 3, Goal.GIVE)
    assert str(result) == PAPER + ", give(3,7)"
    assert result.goal is Goal.GIVE
    check_plan(table1_kb, result)


@pytest.mark.parametrize("goal", list(Goal))
@pytest.mark.parametrize("target", range(1, 9))
def test_every_table1_object_gets_a_valid_shortest_plan(table1_kb: KnowledgeBase, target: int,
                                                         goal: Goal) -> None:
    result = plan(table1_kb, target, goal)
    check_plan(table1_kb, result)
    reference = make_planner("bfs").plan(table1_kb, target, goal)
    assert len(result) == len(reference)


def test_same_kb_same_plan_whatever_the_input_order(table1_kb: KnowledgeBase) -> None:
    objects = list(reversed(table1_kb.objects))
    relations = {r: sorted(table1_kb.pairs(r), reverse=True) for r in Relation}
    shuffled = KnowledgeBase.create(objects, relations)
    assert str(plan(shuffled, 3)) == str(plan(table1_kb, 3)) == PAPER
    assert str(plan(table1_kb, 3)) == PAPER


def test_independent_removals_go_by_increasing_id() -> None:
    scene = wide_scene(9)
    result = plan(scene.kb, scene.target)
    assert result.moved == tuple(range(2, 10))
    assert len(result) == 2 * 8 + 1


def test_symmetry_breaking_keeps_the_optimum() -> None:
    # 4 and 5 both block 2 and 3, which both block 1 (two classes of two), plus a free 6
    # on 1 and an interchangeable pair 7, 8 in front of 6
    kb = kb_from_blocks(range(1, 9), in_front=[(2, 1), (3, 1), (4, 2), (5, 2), (4, 3), (5, 3),
                                               (7, 6), (8, 6)], on_top=[(6, 1)])
    for goal in Goal:
        result = plan(kb, 1, goal)
        check_plan(kb, result)
        reference = make_planner("bfs").plan(kb, 1, goal)
        plain = AspPlanner(PlannerConfig(search_control=False)).plan(kb, 1, goal)
        assert len(result) == len(reference) == len(plain) == 15 + (goal is Goal.GIVE)
        assert result.moved == (4, 5, 2, 3, 7, 8, 6)
        # the tie-break alone picks the same order: symmetry breaking only prunes
        unbroken = AspPlanner(PlannerConfig(break_symmetry=False)).plan(kb, 1, goal)
        assert unbroken == result


def test_symmetry_breaking_shrinks_the_ground_program_not_the_plan() -> None:
    scene = wide_scene(12)
    broken = plan(scene.kb, 1)
    unbroken = AspPlanner(PlannerConfig(break_symmetry=False)).plan(scene.kb, 1)
    assert broken == unbroken
    assert broken.moved == tuple(range(2, 13))
    assert broken.stats is not None and unbroken.stats is not None
    assert broken.stats.atoms < unbroken.stats.atoms


def test_names_and_categories_cannot_inject_asp(table1_kb: KnowledgeBase) -> None:
    evil = ['x). #false.', 'a. :- target(X).', '"). :- occurs(A,T). %', "#show.", "3) :- .",
            "-h(holding(3),7).", "ice tea\n#program step(t). :- occurs(grasp(X),t-1)."]
    objects = [KBObject(o.id, evil[i % len(evil)], (evil[(i + 1) % len(evil)], *o.categories))
               for i, o in enumerate(table1_kb.objects)]
    relations = {r: table1_kb.pairs(r) for r in Relation}
    hostile = KnowledgeBase.create(objects, relations)
    assert str(plan(hostile, 3)) == PAPER
    assert str(plan(hostile, 3, Goal.GIVE)) == PAPER + ", give(3,7)"


def test_unknown_target_is_a_clear_error(table1_kb: KnowledgeBase) -> None:
    with pytest.raises(UnknownTargetError, match=r"target 9 .*objects: 1, 2, 3"):
        plan(table1_kb, 9)


def test_blocking_cycle_is_reported_before_solving() -> None:
    kb = kb_from_blocks([1, 2, 3, 4], in_front=[(2, 1), (1, 3)], on_top=[(3, 2)])
    with pytest.raises(BlockingCycleError) as info:
        plan(kb, 1)
    assert set(info.value.cycle) == {1, 2, 3}
    assert "cycle" in str(info.value) and "3 is on 2" in str(info.value)
    # 4 is free: the cycle does not concern it
    assert str(plan(kb, 4)) == "grasp(4,0)"


def test_two_cycle_from_an_untrusted_kb_is_reported() -> None:
    # the plain constructor does not validate: A behind B and B behind A
    objs = (KBObject(1, "a", ()), KBObject(2, "b", ()))
    rel: dict[Relation, frozenset[tuple[int, int]]] = {r: frozenset() for r in Relation}
    rel[Relation.BEHIND] = frozenset({(1, 2), (2, 1)})
    with pytest.raises(BlockingCycleError, match="cycle"):
        plan(KnowledgeBase(objs, rel), 1)


def test_without_cycle_detection_the_horizon_cap_still_ends_the_search() -> None:
    kb = kb_from_blocks([1, 2, 3], in_front=[(2, 1), (3, 2)], on_top=[(2, 3)])
    planner = AspPlanner(PlannerConfig(detect_cycles=False))
    with pytest.raises(HorizonLimitError, match="horizon limit of 6"):
        planner.plan(kb, 1)


def test_horizon_limit_below_the_bound_is_reported_without_solving(
        table1_kb: KnowledgeBase) -> None:
    with pytest.raises(HorizonLimitError, match=r"at least 7 steps.*limit of 5"):
        AspPlanner(PlannerConfig(max_horizon=5)).plan(table1_kb, 3)
    assert len(AspPlanner(PlannerConfig(max_horizon=7)).plan(table1_kb, 3)) == 7


@pytest.mark.parametrize("config", [
    PlannerConfig(use_lower_bound=False),
    PlannerConfig(prune=False),
    PlannerConfig(search_control=False),
    PlannerConfig(prune=False, use_lower_bound=False, search_control=False),
], ids=["no-bound", "no-pruning", "no-search-control", "plain-theory"])
def test_every_configuration_finds_the_same_length(table1_kb: KnowledgeBase,
                                                    config: PlannerConfig) -> None:
    result = AspPlanner(config).plan(table1_kb, 3)
    check_plan(table1_kb, result)
    assert len(result) == 7
    assert set(result.moved) == {2, 6, 7}
    stats = result.stats
    assert stats is not None
    if not config.use_lower_bound:
        # the solver proved horizons 0..6 unsatisfiable itself
        assert stats.solver_calls == 8 and stats.lower_bound == 0
    if not config.prune:
        assert stats.movable == 8


def test_random_scenes_solve_at_the_bound_with_one_call() -> None:
    for n in (10, 25):
        scene = random_scene(seed=n, n=n)
        result = plan(scene.kb, scene.target)
        check_plan(scene.kb, result)
        assert result.stats is not None and result.stats.solver_calls == 1
        assert len(result) == result.stats.lower_bound


def test_ids_beyond_32_bits_are_a_clear_error() -> None:
    kb = kb_from_blocks([1, 2**40], in_front=[(2**40, 1)])
    with pytest.raises(PlanningError, match="32-bit"):
        plan(kb, 1)
    assert len(make_planner("bfs").plan(kb, 1)) == 3


def test_bad_configuration_is_rejected() -> None:
    with pytest.raises(PlanningError):
        PlannerConfig(max_horizon=-1)
    with pytest.raises(PlanningError):
        PlannerConfig(time_limit_s=0)
    with pytest.raises(PlanningError, match="unknown planner"):
        make_planner("graphplan")
