from __future__ import annotations

from pipeline.kb import KnowledgeBase
from pipeline.planning import BlockingGraph, Goal
from tests.pipeline.planning.synthetic import kb_from_blocks, wide_scene


def test_table1_blockers_of_3(table1_kb: KnowledgeBase) -> None:
    graph = BlockingGraph.from_kb(table1_kb)
    assert graph.direct(3) == {2, 6, 7}          # 2 on it, 6 and 7 in front
    assert graph.direct(2) == {6, 7}
    assert graph.relevant(3) == {2, 3, 6, 7}
    assert graph.lower_bound(3) == 7
    assert graph.lower_bound(3, Goal.GIVE) == 8
    assert graph.find_cycle(3) is None
    assert BlockingGraph.explain(table1_kb, 3, 2) == "2 is on 3"
    assert BlockingGraph.explain(table1_kb, 3, 6) == "6 is in front of 3"


def test_earliest_grasp_is_two_steps_per_transitive_blocker(table1_kb: KnowledgeBase) -> None:
    graph = BlockingGraph.from_kb(table1_kb)
    assert graph.earliest_grasps([2, 3, 6, 7]) == {2: 4, 3: 6, 6: 0, 7: 0}
    # the target's earliest grasp is the last step of the lower bound
    assert graph.earliest_grasps([3])[3] == graph.lower_bound(3) - 1
    chain = BlockingGraph.from_kb(kb_from_blocks([1, 2, 3], in_front=[(2, 1), (3, 2)]))
    assert chain.earliest_grasps([1, 2, 3]) == {1: 4, 2: 2, 3: 0}


def test_interchangeable_objects_are_ranked_by_id(table1_kb: KnowledgeBase) -> None:
    graph = BlockingGraph.from_kb(table1_kb)
    # 6 and 7 both block exactly 2 and 3 (among 3's relevant objects) and are free
    assert graph.interchangeable_ranks(graph.relevant(3), 3) == {2: 0, 3: 0, 6: 0, 7: 1}
    # over all objects they differ: 6 also blocks 1, 7 also blocks 4
    assert set(graph.interchangeable_ranks(table1_kb.ids, 3).values()) == {0}
    wide = BlockingGraph.from_kb(wide_scene(6).kb)
    assert wide.interchangeable_ranks(range(1, 7), 1) == {1: 0, 2: 0, 3: 1, 4: 2, 5: 3, 6: 4}
    # the target is never in a class, even when it looks like another object
    free = BlockingGraph.from_kb(kb_from_blocks([1, 2, 3]))
    assert free.interchangeable_ranks([1, 2, 3], 2) == {1: 0, 2: 0, 3: 1}


def test_irrelevant_objects_are_not_in_the_closure(table1_kb: KnowledgeBase) -> None:
    graph = BlockingGraph.from_kb(table1_kb)
    assert graph.relevant(1) == {1, 5, 6}
    assert graph.relevant(8) == {8}
    assert graph.lower_bound(8) == 1


def test_wide_scene_bound_counts_every_blocker() -> None:
    scene = wide_scene(12)
    graph = BlockingGraph.from_kb(scene.kb)
    assert graph.direct(1) == set(range(2, 13))
    assert graph.lower_bound(1) == 2 * 11 + 1


def test_cycle_is_found_and_ordered() -> None:
    # 1 waits for 2 (2 in front), 2 waits for 3 (3 on 2), 3 waits for 1 (1 in front of 3)
    kb = kb_from_blocks([1, 2, 3, 4], in_front=[(2, 1), (1, 3)], on_top=[(3, 2)])
    graph = BlockingGraph.from_kb(kb)
    cycle = graph.find_cycle(1)
    assert cycle is not None and set(cycle) == {1, 2, 3}
    for a, b in zip(cycle, (*cycle[1:], cycle[0]), strict=True):
        assert b in graph.direct(a)
    assert graph.find_cycle(4) is None


def test_cycle_behind_the_target_is_found() -> None:
    # 4 stands in front of 3 while 3 stands on 4: each waits for the other
    kb = kb_from_blocks([1, 2, 3, 4], in_front=[(2, 1), (3, 2), (4, 3)], on_top=[(3, 4)])
    cycle = BlockingGraph.from_kb(kb).find_cycle(1)
    assert cycle is not None and set(cycle) == {3, 4}
