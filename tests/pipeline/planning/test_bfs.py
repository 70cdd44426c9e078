from __future__ import annotations

import pytest

from pipeline.kb import KnowledgeBase
from pipeline.planning import (
    BfsPlanner,
    Goal,
    GoalUnreachableError,
    HorizonLimitError,
    MemoryLimitError,
    PlannerConfig,
    PlanningTimeoutError,
    SearchLimitError,
    UnknownTargetError,
    check_plan,
)
from tests.pipeline.planning.synthetic import kb_from_blocks, random_scene, wide_scene


def test_bfs_finds_the_papers_length(table1_kb: KnowledgeBase) -> None:
    result = BfsPlanner().plan(table1_kb, 3)
    check_plan(table1_kb, result)
    assert len(result) == 7 and set(result.moved) == {2, 6, 7}
    assert result.stats is not None and result.stats.planner == "bfs"
    give = BfsPlanner().plan(table1_kb, 3, Goal.GIVE)
    assert len(give) == 8 and str(give.steps[-1]) == "give(3,7)"


def test_bfs_proves_a_cycle_unsolvable() -> None:
    kb = kb_from_blocks([1, 2, 3], in_front=[(2, 1), (3, 2)], on_top=[(2, 3)])
    with pytest.raises(GoalUnreachableError, match="exhausted"):
        BfsPlanner().plan(kb, 1)


def test_bfs_gives_up_beyond_its_budget() -> None:
    scene = wide_scene(12)
    with pytest.raises(SearchLimitError, match="gave up"):
        BfsPlanner(max_states=100).plan(scene.kb, 1)


def test_bfs_unknown_target(table1_kb: KnowledgeBase) -> None:
    with pytest.raises(UnknownTargetError):
        BfsPlanner().plan(table1_kb, 0)


def test_bfs_honours_the_time_limit() -> None:
    # issue 7.7: on a 200-object KB the search ran for minutes, into a MemoryError
    scene = random_scene(1, 200)
    with pytest.raises(PlanningTimeoutError, match="breadth-first search stopped at horizon"):
        BfsPlanner(PlannerConfig(time_limit_s=0.05)).plan(scene.kb, scene.target)


def test_bfs_honours_the_memory_limit() -> None:
    scene = random_scene(1, 200)
    with pytest.raises(MemoryLimitError, match="memory limit of 1 MiB") as info:
        BfsPlanner(PlannerConfig(memory_limit_mb=1)).plan(scene.kb, scene.target)
    assert 1 < info.value.needed_mb < 1.1


def test_bfs_honours_the_horizon_limit(table1_kb: KnowledgeBase) -> None:
    with pytest.raises(HorizonLimitError, match="horizon limit of 6 steps"):
        BfsPlanner(PlannerConfig(max_horizon=6)).plan(table1_kb, 3)
    assert len(BfsPlanner(PlannerConfig(max_horizon=7)).plan(table1_kb, 3)) == 7
