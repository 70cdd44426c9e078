"""PlannerConfig: limits are finite positive numbers up to a documented maximum."""

from __future__ import annotations

import math

import pytest

from pipeline.planning import (
    MAX_HORIZON,
    MAX_MEMORY_LIMIT_MB,
    MAX_TIME_LIMIT_S,
    PLANNERS,
    PlannerConfig,
    PlanningError,
    make_planner,
)


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan, 0, 0.0, -1, True,
                                   MAX_TIME_LIMIT_S * 1.5, "5"])
def test_bad_time_limits_name_the_field_value_and_bounds(value: object) -> None:
    with pytest.raises(PlanningError) as info:
        PlannerConfig(time_limit_s=value)  # type: ignore[arg-type]
    message = str(info.value)
    assert message.startswith("time_limit_s must be a finite number of seconds in (0, 86400]")
    assert repr(value) in message


@pytest.mark.parametrize("value", [math.inf, math.nan, 0, -2048, MAX_MEMORY_LIMIT_MB + 1, None])
def test_bad_memory_limits(value: object) -> None:
    with pytest.raises(PlanningError, match=r"memory_limit_mb must be a finite number of MiB"):
        PlannerConfig(memory_limit_mb=value)  # type: ignore[arg-type]


@pytest.mark.parametrize(("field", "value"), [
    ("max_horizon", -1), ("max_horizon", MAX_HORIZON + 1), ("max_horizon", 2.0),
    ("max_horizon", True), ("threads", 0), ("threads", 65), ("prune", 1),
])
def test_bad_counts_and_switches(field: str, value: object) -> None:
    with pytest.raises(PlanningError, match=field):
        PlannerConfig(**{field: value})  # type: ignore[arg-type]


def test_limits_at_the_maximum_are_accepted() -> None:
    cfg = PlannerConfig(time_limit_s=MAX_TIME_LIMIT_S, memory_limit_mb=MAX_MEMORY_LIMIT_MB,
                        max_horizon=MAX_HORIZON)
    assert cfg.time_limit_s == 86_400


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_registered_planner_takes_the_config(name: str) -> None:
    cfg = PlannerConfig(time_limit_s=5)
    planner = make_planner(name, cfg)
    assert planner.name == name and planner.config is cfg  # type: ignore[attr-defined]
    assert make_planner(name).config == PlannerConfig()  # type: ignore[attr-defined]


def test_unknown_planner() -> None:
    with pytest.raises(PlanningError, match=r"unknown planner 'graphplan' \(registered: asp, bfs"):
        make_planner("graphplan")
