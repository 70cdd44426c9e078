"""Replay outputs as messages of the log format (the derived MCAP's topics).

Project schemas on ``/kb`` (:mod:`replay.kbmsg`), ``/parse``, ``/grounding``, ``/plan`` and
``/dialogue/robot`` (the replies given now, ``kejia.DialogueTurn``), the KB's objects as
``foxglove.SceneUpdate`` on ``/kb/scene`` (a box and a label per object in ``base_link``,
so that Foxglove shows them), and the reasons stages were skipped as ``foxglove.Log`` on
``/replay/log``. Every message is stamped with the capture time of its input.
"""

from __future__ import annotations

from typing import Any

from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.SceneEntityDeletion_pb2 import SceneEntityDeletion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.message import Message

from pipeline.kb import KnowledgeBase
from recorder.logformat import to_timestamp
from recorder.proto.kejia import (
    dialogue_pb2,
    grounding_pb2,
    knowledge_base_pb2,
    parse_pb2,
    plan_pb2,
)
from recorder.topics import BASE_LINK, GROUNDING, KB, PARSE, PLAN
from replay.kbmsg import kb_to_message
from replay.outputs import (
    DialogueOutput,
    GroundingOutput,
    KBOutput,
    Output,
    ParseOutput,
    PlanOutput,
    SkipOutput,
)

__all__ = ["DERIVED_TOPICS", "KB_SCENE", "REPLAY_LOG", "ROBOT_REPLIES", "output_messages",
           "scene_update"]

KB_SCENE = "/kb/scene"
ROBOT_REPLIES = "/dialogue/robot"
REPLAY_LOG = "/replay/log"

DERIVED_TOPICS: dict[str, type[Message]] = {
    KB: knowledge_base_pb2.KnowledgeBase,
    KB_SCENE: SceneUpdate,
    PARSE: parse_pb2.Parse,
    GROUNDING: grounding_pb2.Grounding,
    PLAN: plan_pb2.Plan,
    ROBOT_REPLIES: dialogue_pb2.DialogueTurn,
    REPLAY_LOG: Log,
}
"""Topic -> message class of the derived MCAP, in the order the channels are written."""

# A colour per object, cycling (RGBA in 0..1); label text is white.
_PALETTE = ((0.90, 0.30, 0.25), (0.25, 0.60, 0.90), (0.30, 0.75, 0.35), (0.95, 0.70, 0.20),
            (0.60, 0.40, 0.80), (0.20, 0.75, 0.75), (0.90, 0.45, 0.70), (0.55, 0.55, 0.55))


def scene_update(kb: KnowledgeBase, stamp_ns: int) -> Any:
    """The KB's objects as Foxglove scene entities (previous entities deleted first)."""
    ts = to_timestamp(stamp_ns)
    msg: Any = SceneUpdate()
    msg.deletions.add(timestamp=ts, type=SceneEntityDeletion.ALL)
    for o in kb.objects:
        if o.position is None or o.size is None:
            continue
        entity = msg.entities.add(timestamp=ts, frame_id=BASE_LINK, id=f"object-{o.id}",
                                  frame_locked=True)
        entity.metadata.add(key="name", value=o.name)
        entity.metadata.add(key="categories", value=", ".join(o.categories))
        cube = entity.cubes.add()
        cube.pose.position.x, cube.pose.position.y, cube.pose.position.z = o.position
        cube.pose.orientation.w = 1.0
        cube.size.x, cube.size.y, cube.size.z = o.size
        r, g, b = _PALETTE[o.id % len(_PALETTE)]
        cube.color.r, cube.color.g, cube.color.b, cube.color.a = r, g, b, 0.6
        text = entity.texts.add(billboard=True, font_size=14.0, scale_invariant=True,
                                text=f"{o.id} {o.name}")
        text.pose.position.x, text.pose.position.y = o.position[0], o.position[1]
        text.pose.position.z = o.position[2] + o.size[2] / 2 + 0.03
        text.pose.orientation.w = 1.0
        text.color.r = text.color.g = text.color.b = text.color.a = 1.0
    return msg


def output_messages(output: Output) -> list[tuple[str, Message]]:
    """The derived messages of one output (topic, message), in a fixed order."""
    ts = to_timestamp(output.stamp_ns)
    if isinstance(output, KBOutput):
        return [(KB, kb_to_message(output.kb, output.stamp_ns)),
                (KB_SCENE, scene_update(output.kb, output.stamp_ns))]
    if isinstance(output, ParseOutput):
        return [(PARSE, parse_pb2.Parse(timestamp=ts, utterance=output.utterance,
                                        logical_form=output.lf_text,
                                        derivation=output.derivation,
                                        score=output.score, ok=output.ok))]
    if isinstance(output, GroundingOutput):
        return [(GROUNDING, grounding_pb2.Grounding(
            timestamp=ts, logical_form=output.lf_text, object_ids=list(output.object_ids),
            status=output.status))]
    if isinstance(output, DialogueOutput):
        return [(ROBOT_REPLIES, dialogue_pb2.DialogueTurn(timestamp=ts, speaker="robot",
                                                          text=output.reply.text,
                                                          confidence=1.0))]
    if isinstance(output, PlanOutput):
        msg: Any = plan_pb2.Plan(timestamp=ts, target=output.target)
        plan = output.plan
        if plan is not None:
            for s in plan.steps:
                msg.steps.add(action=s.action.value, object=s.object_id, step=s.step)
            st = plan.stats
            msg.statistics.satisfiable = True
            msg.statistics.horizon = len(plan) if st is None else st.horizon
            if st is not None:
                msg.statistics.models = st.models
                msg.statistics.choices = st.choices
                msg.statistics.conflicts = st.conflicts
                msg.statistics.atoms = st.atoms
                msg.statistics.rules = st.rules
        else:
            msg.statistics.satisfiable = False
        return [(PLAN, msg)]
    if isinstance(output, SkipOutput):
        return [(REPLAY_LOG, Log(timestamp=ts, level=Log.WARNING, name=output.stage,
                                 message=f"{output.stage}: {output.reason}"))]
    return []
