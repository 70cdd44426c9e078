"""The planners' bounds: ground-size estimates, chunked grounding, time and memory limits."""

from __future__ import annotations

import pytest

from pipeline.planning import (
    AspPlanner,
    BlockingGraph,
    Goal,
    MemoryLimitError,
    PlannerConfig,
    PlanningTimeoutError,
    check_plan,
)
from pipeline.planning.budget import Deadline, chunked, ground_bounded, ground_units
from tests.pipeline.planning.synthetic import random_scene, wide_scene


@pytest.mark.parametrize("scene", [wide_scene(40), random_scene(3, 60), random_scene(5, 30)],
                         ids=["wide40", "random60", "random30"])
@pytest.mark.parametrize("goal", list(Goal))
def test_the_estimate_tracks_the_ground_program(scene, goal: Goal) -> None:  # type: ignore[no-untyped-def]
    """clingo's atoms + rules stay 2 to 3.2 times the estimate (what BYTES_PER_UNIT assumes)."""
    result = AspPlanner().plan(scene.kb, scene.target, goal)
    assert result.stats is not None
    graph = BlockingGraph.from_kb(scene.kb)
    movable = sorted(graph.relevant(scene.target))
    earliest = graph.earliest_grasps(movable)
    for x, k in graph.interchangeable_ranks(movable, scene.target).items():
        earliest[x] += 2 * k
    relations = sum(len(scene.kb.pairs(r)) for r in ("behind", "above"))  # type: ignore[arg-type]
    units = sum(ground_units(earliest.values(), relations, range(1, len(result) + 1),
                             goal is Goal.GIVE))
    ratio = (result.stats.atoms + result.stats.rules) / units
    assert 2.0 <= ratio <= 3.2, ratio


def test_units_count_open_windows() -> None:
    # objects with earliest grasps 0, 0, 2: step 1 (grasp at 0): 2 candidates; step 2
    # (put-down at 1): those grasped from 0; step 3 (grasp at 2): all three
    assert ground_units([0, 0, 2], 5, range(1, 5)) == [2 + 6, 2 + 6, 3 + 6, 3 + 6]
    assert ground_units([0], 0, range(2, 3), give=True) == [3]


def test_chunks_respect_the_limit_and_keep_order() -> None:
    assert chunked("abcde", [3, 3, 3, 9, 1], limit=6) == [["a", "b"], ["c"], ["d"], ["e"]]
    assert chunked([], [], limit=6) == []


def test_ground_bounded_stops_at_the_deadline() -> None:
    import threading

    release = threading.Event()
    done: list[int] = []

    def ground(chunk: int) -> None:
        done.append(chunk)
        release.wait(5)

    with pytest.raises(TimeoutError):
        ground_bounded(ground, [1, 2, 3], Deadline.start(0.05), TimeoutError)
    release.set()
    assert done[0] == 1  # the worker stops after the chunk it was in
    ground_bounded(done.append, [4, 5], Deadline.start(None), TimeoutError)
    assert done[-2:] == [4, 5]


def test_ground_bounded_hands_errors_to_the_caller() -> None:
    def ground(chunk: int) -> None:
        raise RuntimeError(f"bad chunk {chunk}")

    with pytest.raises(RuntimeError, match="bad chunk 1"):
        ground_bounded(ground, [1], Deadline.start(10), TimeoutError)


def test_asp_time_limit_bounds_grounding() -> None:
    # issue 7.7: --time-limit bounded each solver call but not grounding (seconds here)
    scene = wide_scene(150)
    with pytest.raises(PlanningTimeoutError, match=r"grounding stopped at horizon 299"):
        AspPlanner(PlannerConfig(time_limit_s=0.01)).plan(scene.kb, 1)


def test_asp_memory_limit_is_checked_before_grounding() -> None:
    scene = wide_scene(2000)  # would take minutes and gigabytes to ground
    with pytest.raises(MemoryLimitError, match="memory limit of 2048 MiB") as info:
        AspPlanner().plan(scene.kb, 1)
    assert info.value.needed_mb > 2048
    small = wide_scene(8)
    check_plan(small.kb, AspPlanner(PlannerConfig(memory_limit_mb=1)).plan(small.kb, 1))
