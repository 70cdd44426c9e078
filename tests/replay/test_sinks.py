"""The derived MCAP: project schemas and Foxglove scene boxes on the input's time base."""

from __future__ import annotations

import io

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from pipeline.kb import KnowledgeBase, Relation
from replay.kbmsg import kb_from_message
from replay.messages import DERIVED_TOPICS
from replay.outputs import DialogueOutput, KBOutput, PlanOutput
from replay.run import replay_recording
from tests.conftest import RECORDINGS


def test_derived_mcap_topics_times_and_contents(table1_kb: KnowledgeBase) -> None:
    run = replay_recording([RECORDINGS / "table1.mcap"])
    reader = make_reader(io.BytesIO(run.derived), decoder_factories=[DecoderFactory()])
    summary = reader.get_summary()
    assert summary is not None
    assert [c.topic for c in summary.channels.values()] == list(DERIVED_TOPICS)
    got: dict[str, list[tuple[int, int, object]]] = {}
    for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
        got.setdefault(channel.topic, []).append((message.log_time, message.publish_time,
                                                  decoded))
    (kb_out,) = run.result.of(KBOutput)
    ((kb_log, kb_pub, kb_msg),) = got["/kb"]
    assert (kb_log, kb_pub) == (kb_out.log_ns, kb_out.stamp_ns)
    kb, stamp = kb_from_message(kb_msg)
    assert stamp == kb_out.stamp_ns
    assert {r: kb.pairs(r) for r in Relation} == {r: table1_kb.pairs(r) for r in Relation}
    ((_, _, scene),) = got["/kb/scene"]
    assert len(scene.entities) == 8 and scene.deletions[0].type == 1  # ALL, then the boxes
    porridge = next(e for e in scene.entities if e.id == "object-3")
    assert porridge.frame_id == "base_link" and porridge.texts[0].text == "3 porridge"
    assert abs(porridge.cubes[0].size.z - kb.object(3).size[2]) < 1e-12  # type: ignore[index]
    replies = [d.reply.text for d in run.result.of(DialogueOutput)]
    assert [m.text for _, _, m in got["/dialogue/robot"]] == replies
    assert [t for t, _, _ in got["/parse"]] == [d.log_ns for d in run.result.of(DialogueOutput)]
    (plan_out,) = run.result.of(PlanOutput)
    ((plan_log, _, plan),) = got["/plan"]
    assert plan_log == plan_out.log_ns and plan.target == 3
    assert [f"{s.action}({s.object},{s.step})" for s in plan.steps][-1] == "give(3,7)"
    assert plan.statistics.satisfiable and plan.statistics.horizon == 8
    meta = {r.name: r.metadata for r in reader.iter_metadata()}
    assert meta["replay"]["format"] == "kejia.replay/1" and "recording" in meta
    assert run.row["turns"] == 3 and run.row["plan_lengths"] == [8]
