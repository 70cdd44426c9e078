"""The replay engine on the sample: the paper's example, log times, schedules, determinism,
windows, and recordings that lack what a stage needs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning import Goal
from recorder import topics
from recorder.edit import filter_recording
from recorder.selection import Selection
from replay.engine import ReplayConfig, planner_config, run_replay
from replay.errors import ReplayError
from replay.outputs import DialogueOutput, KBOutput, ParseOutput, PlanOutput, SkipOutput
from replay.player import Window
from replay.reader import open_recording
from replay.run import replay_recording
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"


def _replay(config: ReplayConfig | None = None, path: Path = SAMPLE):
    with open_recording(path) as rec:
        return run_replay(rec, config)


def test_ground_truth_replay_reproduces_the_papers_example(table1_kb: KnowledgeBase) -> None:
    result = _replay()
    (kb_out,) = result.of(KBOutput)
    assert {r: kb_out.kb.pairs(r) for r in Relation} == {r: table1_kb.pairs(r) for r in Relation}
    turns = result.of(DialogueOutput)
    assert [t.user for t in turns] == ["Tell me what objects are on the table?", "I want food",
                                       "The food is below a box"]
    assert turns[0].reply.candidates == frozenset(range(1, 9))
    assert turns[1].reply.candidates == {3, 8}
    assert turns[2].reply.goal is not None and turns[2].reply.goal.object_id == 3
    (plan,) = result.of(PlanOutput)
    assert plan.plan is not None and str(plan.plan).endswith("grasp(3,6), give(3,7)")
    assert set(plan.plan.moved) == {2, 6, 7}


def test_hold_goal_gives_the_seven_step_plan() -> None:
    (plan,) = _replay(ReplayConfig(goal=Goal.HOLD)).of(PlanOutput)
    assert plan.plan is not None and len(plan.plan) == 7


def test_every_output_carries_the_log_time_of_its_input() -> None:
    with open_recording(SAMPLE) as rec:
        turn_times = {m.log_ns: m.publish_ns for m in rec.messages([topics.DIALOGUE])
                      if m.sample.speaker == "user"}  # type: ignore[union-attr]
        gt_times = {m.log_ns: m.publish_ns for m in rec.messages([topics.SIM_GROUND_TRUTH])}
        result = run_replay(rec)
    for out in result.outputs:
        if isinstance(out, KBOutput):
            assert gt_times[out.log_ns] == out.stamp_ns
        elif isinstance(out, ParseOutput | DialogueOutput | PlanOutput):
            assert turn_times[out.log_ns] == out.stamp_ns
    # the KB of the first turn is of the latest frame before it; the scene does not change,
    # so the later turns keep it (the 'turn' schedule perceives only a changed scene)
    turns = result.of(DialogueOutput)
    first = max(t for t in gt_times if t <= turns[0].log_ns)
    assert [d.kb_log_ns for d in turns] == [first] * 3


def test_schedules_choose_which_observations_become_kbs() -> None:
    first_gt = min(_gt_log_times())
    every = _replay(ReplayConfig(schedule="every", every_n=5)).of(DialogueOutput)
    change = _replay(ReplayConfig(schedule="change")).of(DialogueOutput)
    turn = _replay(ReplayConfig(schedule="turn")).of(DialogueOutput)
    # the scene is static: 'change' computes once, from the first frame
    assert {d.kb_log_ns for d in change} == {first_gt}
    assert [d.kb_log_ns for d in turn] != [d.kb_log_ns for d in every]
    assert [d.reply.text for d in every] == [d.reply.text for d in turn]
    with pytest.raises(ReplayError, match="unknown schedule 'sometimes'"):
        ReplayConfig(schedule="sometimes")
    with pytest.raises(ReplayError, match=r"unknown planner 'nope' \(known: asp, bfs"):
        ReplayConfig(planner="nope")


def _gt_log_times() -> list[int]:
    with open_recording(SAMPLE) as rec:
        return [m.log_ns for m in rec.messages([topics.SIM_GROUND_TRUTH])]


def test_digest_is_the_same_on_every_run_and_at_every_rate() -> None:
    a = replay_recording([SAMPLE])
    b = replay_recording([SAMPLE], rate=500.0)
    assert a.digest == b.digest and a.derived == b.derived
    assert a.digest.startswith("sha256:") and len(a.digest) == 7 + 64
    assert "time" not in json.dumps(a.summary["plans"])  # no timings in what is compared


def test_a_window_leaves_out_the_turns_outside_it() -> None:
    result = _replay(ReplayConfig(window=Window(1.0, None)))
    turns = result.of(DialogueOutput)
    assert [t.user for t in turns] == ["I want food", "The food is below a box"]
    assert turns[-1].reply.goal is not None  # 'food' then 'below a box' still narrows to 3


def test_a_failing_plan_is_an_output_with_the_reason() -> None:
    (plan,) = _replay(ReplayConfig(planner_config=planner_config(["max_horizon=2"]))).of(
        PlanOutput)
    assert plan.plan is None and plan.error and "horizon" in plan.error


def test_planner_options_are_checked() -> None:
    with pytest.raises(ReplayError, match="prune"):
        planner_config(["prune=maybe"])
    with pytest.raises(ReplayError, match="KEY=VALUE"):
        planner_config(["speed=3"])


def test_a_recording_without_depth_skips_perception_with_the_reason(tmp_path: Path) -> None:
    no_depth = tmp_path / "no_depth.mcap"
    filter_recording(SAMPLE, no_depth, Selection(exclude=frozenset({topics.KINECT_DEPTH})))
    result = _replay(ReplayConfig(kb_source="perception"), no_depth)
    skips = result.of(SkipOutput)
    assert any(s.stage == "perception" and "/kinect/depth" in s.reason for s in skips)
    assert sum(s.stage == "dialogue" for s in skips) == 3  # every user turn, with the reason
    assert all("/kinect/depth" in s.reason for s in skips if s.stage == "dialogue")
    assert result.sync is not None and result.sync.rgb_unpaired == 22


def test_a_recording_of_another_robot_replays_its_known_topics(tmp_path: Path) -> None:
    path = tmp_path / "other_robot.mcap"
    with open(SAMPLE, "rb") as src, open(path, "wb") as dst:
        reader = make_reader(src)
        writer = Writer(dst)
        writer.start(profile="", library="another robot")
        ids: dict[int, int] = {}
        schemas: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages(
                topics=[topics.DIALOGUE, topics.SIM_GROUND_TRUTH]):
            if channel.id not in ids:
                if schema.id not in schemas:
                    schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                                schema.data)
                ids[channel.id] = writer.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id], channel.metadata)
            writer.add_message(ids[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
        joint = writer.register_schema("other.JointState", "jsonschema", b"{}")
        ch = writer.register_channel("/joint_states", "json", joint)
        for i in range(5):
            writer.add_message(ch, 1767225600001000000 + i * 10**8, b'{"q": [0.1]}',
                               1767225600001000000 + i * 10**8, i)
        writer.finish()
    result = _replay(None, path)
    assert result.unknown_topics == {"/joint_states": "other.JointState"}
    assert len(result.of(DialogueOutput)) == 3 and len(result.of(PlanOutput)) == 1


def test_the_package_exports_its_verbs_and_records() -> None:
    import replay

    for name in replay.__all__:
        assert getattr(replay, name) is not None
    assert replay.replay_recording is replay_recording
    with pytest.raises(AttributeError):
        _ = replay.no_such_name  # type: ignore[attr-defined]


def test_a_plural_request_is_planned_for_each_referent_in_turn(table1_kb: KnowledgeBase) -> None:
    # issue 13 B: "all the drinks behind the can" are fetched in turn (2, then 4); the
    # replay plans each, the second on the table without what the first took away
    from pipeline.language.parser import SemanticParser
    from recorder.samples import DialogueTurn
    from replay.engine import _Dialogue

    outputs: list = []
    stages = _Dialogue(ReplayConfig(), outputs.append, SemanticParser.default())
    stages.set_kb(table1_kb, 0)
    stages.user_turn(1, DialogueTurn(1, "user", "bring me all the drinks behind the can", 1.0),
                     "")
    plans = [o for o in outputs if isinstance(o, PlanOutput)]
    assert [p.target for p in plans] == [2, 4]
    first, second = (p.plan for p in plans)
    assert first is not None and second is not None
    taken = {2, *first.moved}
    assert not taken & {s.object_id for s in second.steps}  # nothing fetched twice
    assert second.target == 4


class _BlasThreads:
    """A sink that notes the BLAS and OpenCV thread counts while the outputs are written."""

    def __init__(self) -> None:
        self.seen: set[int] = set()
        self.opencv: set[int] = set()

    def write(self, output: object) -> None:
        import cv2
        from threadpoolctl import threadpool_info

        self.seen.update(p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas")
        self.opencv.add(cv2.getNumThreads())

    def close(self, context: object) -> bytes:
        return b""


def test_a_replay_caps_the_native_threads_and_the_outputs_do_not_depend_on_it() -> None:
    import cv2
    from threadpoolctl import threadpool_info, threadpool_limits

    capped, free = _BlasThreads(), _BlasThreads()
    opencv = cv2.getNumThreads()
    cv2.setNumThreads(2)
    try:
        with threadpool_limits(limits=2, user_api="blas"):  # as on a 2-core machine
            before = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
            a = replay_recording([SAMPLE], sinks=(capped,))
            b = replay_recording([SAMPLE], sinks=(free,), threads=None)
            after = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
        assert cv2.getNumThreads() == 2  # the cap ends with the replay
    finally:
        cv2.setNumThreads(opencv)
    assert capped.seen == {1} and free.seen == {2}
    assert capped.opencv == {1} and free.opencv == {2}
    assert after == before
    assert a.digest == b.digest
    with pytest.raises(ReplayError, match="threads must be >= 1"):
        replay_recording([SAMPLE], threads=0)
