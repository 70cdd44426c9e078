from __future__ import annotations

import pytest

from pipeline.kb import KnowledgeBase
from pipeline.planning import (
    BfsPlanner,
    Goal,
    GoalUnreachableError,
    SearchLimitError,
    UnknownTargetError,
    check_plan,
)
from pipeline.planning.synthetic import kb_from_blocks, wide_scene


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
