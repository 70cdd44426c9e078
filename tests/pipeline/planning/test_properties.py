"""Property tests: random blocking DAGs, every plan validates and is as short as BFS's."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline.kb import KnowledgeBase
from pipeline.planning import (
    Action,
    AspPlanner,
    BfsPlanner,
    BlockingGraph,
    Goal,
    PlannerConfig,
    check_plan,
    find_violation,
)
from tests.pipeline.planning.strategies import blocking_dags

_BFS_MAX_OBJECTS = 9


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(blocking_dags(3, 40), st.sampled_from(list(Goal)))
def test_every_plan_validates_and_meets_the_bound(scene: tuple[KnowledgeBase, int],
                                                  goal: Goal) -> None:
    kb, target = scene
    result = AspPlanner().plan(kb, target, goal)
    assert find_violation(kb, result) is None, result
    graph = BlockingGraph.from_kb(kb)
    # one grasp and one put-down per transitive blocker, then the target (and the give)
    assert len(result) == graph.lower_bound(target, goal)
    assert set(result.moved) == graph.relevant(target) - {target}
    if len(kb.ids) <= _BFS_MAX_OBJECTS:
        assert len(result) == len(BfsPlanner().plan(kb, target, goal))
    # deterministic: the same KB, given in another order, gives the same plan
    again = KnowledgeBase.create(reversed(kb.objects),
                                 {r: sorted(p, reverse=True) for r, p in kb.relations.items()})
    assert AspPlanner().plan(again, target, goal) == result


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(blocking_dags(3, _BFS_MAX_OBJECTS), st.sampled_from(list(Goal)))
def test_plan_length_equals_the_bfs_optimum(scene: tuple[KnowledgeBase, int],
                                            goal: Goal) -> None:
    kb, target = scene
    result = AspPlanner().plan(kb, target, goal)
    check_plan(kb, result)
    reference = BfsPlanner().plan(kb, target, goal)
    assert len(result) == len(reference)
    # the earliest-grasp windows the ASP grounds are necessary: the BFS optimum, found
    # without them, never grasps an object earlier either
    earliest = BlockingGraph.from_kb(kb).earliest_grasps(kb.ids)
    for p in (result, reference):
        for s in p.steps:
            if s.action is Action.GRASP:
                assert s.step >= earliest[s.object_id], (p, s)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(blocking_dags(3, 6), st.sampled_from(list(Goal)))
def test_the_plain_theory_proves_the_same_optimum(scene: tuple[KnowledgeBase, int],
                                                  goal: Goal) -> None:
    """No pruning, no bound, no search control: clingo proves each shorter horizon UNSAT."""
    kb, target = scene
    plain = PlannerConfig(prune=False, use_lower_bound=False, search_control=False)
    result = AspPlanner(plain).plan(kb, target, goal)
    check_plan(kb, result)
    assert len(result) == len(BfsPlanner().plan(kb, target, goal))
    assert result.stats is not None and result.stats.solver_calls == len(result) + 1
