from __future__ import annotations

import json

import pytest

from pipeline.planning import PLAN_FORMAT, Action, Goal, Plan, PlanningError, PlanStep, SolverStats

PAPER = "grasp(6,0), putdown(6,1), grasp(7,2), putdown(7,3), grasp(2,4), putdown(2,5), grasp(3,6)"


def _paper_plan(stats: SolverStats | None = None) -> Plan:
    return Plan.of([("grasp", 6), ("putdown", 6), ("grasp", 7), ("putdown", 7), ("grasp", 2),
                    ("putdown", 2), ("grasp", 3)], target=3, stats=stats)


def test_plan_prints_like_the_paper() -> None:
    plan = _paper_plan()
    assert str(plan) == PAPER
    assert len(plan) == 7
    assert plan.moved == (6, 7, 2)
    assert plan.actions[:2] == (("grasp", 6), ("putdown", 6))
    assert [PlanStep.parse(s) for s in PAPER.split(", ")] == list(plan.steps)


@pytest.mark.parametrize("action", list(Action))
def test_step_round_trips_through_text(action: Action) -> None:
    step = PlanStep(action, 12, 4)
    assert PlanStep.parse(str(step)) == step
    assert PlanStep.parse(f" {action.value}( 12 , 4 ) ") == step


@pytest.mark.parametrize("text", ["grasp(6)", "jump(6,0)", "grasp 6 0", "grasp(a,0)"])
def test_bad_step_text_is_rejected(text: str) -> None:
    with pytest.raises(PlanningError, match="not a plan step"):
        PlanStep.parse(text)


def test_steps_must_be_numbered_in_order() -> None:
    with pytest.raises(PlanningError, match="numbered"):
        Plan((PlanStep(Action.GRASP, 1, 1),), target=1)


@pytest.mark.parametrize("goal", list(Goal))
def test_json_round_trip_keeps_steps_goal_and_stats(goal: Goal) -> None:
    stats = SolverStats("asp", 7, 7, 4, solver_calls=1, models=1, atoms=10, rules=20,
                        choices=3, conflicts=0, solve_time_s=0.001, total_time_s=0.01)
    plan = Plan(_paper_plan().steps, 3, goal, stats)
    data = json.loads(json.dumps(plan.to_json_dict()))
    assert data["format"] == PLAN_FORMAT
    assert data["plan"] == PAPER
    back = Plan.from_json_dict(data)
    assert back == plan
    assert back.stats == stats
    assert back.goal is goal


def test_json_holds_timings_only_on_request() -> None:
    stats = SolverStats("asp", 7, 7, 4, solver_calls=1, atoms=10, solve_time_s=0.001,
                        total_time_s=0.01)
    plan = _paper_plan(stats)
    plain = plan.to_json_dict()
    assert "timings" not in plain and not any("time" in k for k in plain["stats"])
    assert plain["stats"]["movable"] == 4
    timed = plan.to_json_dict(timings=True)
    assert timed["timings"] == {"solve_s": 0.001, "total_s": 0.01}
    back = Plan.from_json_dict(json.loads(json.dumps(timed)))
    assert back.stats is not None and back.stats.total_time_s == 0.01
    assert Plan.from_json_dict(plain).stats == stats  # times take no part in equality


def test_summary_is_deterministic_unless_timings_are_asked_for() -> None:
    a = SolverStats("asp", 7, 7, 4, solver_calls=1, atoms=1, rules=2, solve_time_s=0.1)
    b = SolverStats("asp", 7, 7, 4, solver_calls=1, atoms=1, rules=2, solve_time_s=0.2)
    assert a.summary() == b.summary() == (
        "asp: horizon 7 (lower bound 7), 4 movable objects, 1 solver call, 1 atom, 2 rules, "
        "0 choices, 0 conflicts")
    assert a.summary(timings=True).endswith(", solve 100.0 ms, total 0.0 ms")
    assert a.relevant == a.movable == 4


def test_stats_do_not_take_part_in_equality() -> None:
    a = _paper_plan(SolverStats("asp", 7, 7, 4, solve_time_s=0.1))
    b = _paper_plan(SolverStats("asp", 7, 7, 4, solve_time_s=0.2))
    assert a == b and hash(a) == hash(b)


@pytest.mark.parametrize("data", [
    {"format": "kejia.plan/9", "target": 3, "steps": []},
    {"target": 3, "steps": [{"action": "fly", "object": 1, "step": 0}]},
    {"steps": []},
    [],
])
def test_malformed_plan_json_is_rejected(data: object) -> None:
    with pytest.raises(PlanningError):
        Plan.from_json_dict(data)  # type: ignore[arg-type]
