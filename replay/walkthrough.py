"""The paper's worked example on a recording: ground truth -> KB -> dialogue -> plan.

This is what ``kejia demo`` runs on the embedded sample. It reads the first
``/sim/ground_truth`` frame into the knowledge base the robot would build with perfect
perception, feeds the recorded user turns of ``/dialogue`` to the dialogue manager in log
order (keeping the recorded robot lines beside the replies it gives now), and plans the
fetch goal the dialogue ends with. Every plan is checked by the independent validator.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from pipeline.dialogue import DialogueManager, Reply
from pipeline.kb import KnowledgeBase
from pipeline.planning import Goal, Plan, check_plan, plan
from recorder.samples import DialogueTurn, GroundTruth
from recorder.topics import DIALOGUE, SIM_GROUND_TRUTH
from replay.errors import ReplayError
from replay.groundtruth import kb_from_ground_truth
from replay.reader import Recording

__all__ = ["DialogueExchange", "Walkthrough", "walk"]


@dataclass(frozen=True, slots=True)
class DialogueExchange:
    """A recorded user turn, the reply the pipeline gives now and the recorded reply."""

    log_ns: int
    user: DialogueTurn
    reply: Reply
    recorded_reply: str | None


@dataclass(frozen=True, slots=True)
class Walkthrough:
    metadata: Mapping[str, str]
    kb: KnowledgeBase
    exchanges: tuple[DialogueExchange, ...]
    plan: Plan | None
    goal: Goal


def walk(recording: Recording, *, goal: Goal = Goal.GIVE,
         manager: Callable[[KnowledgeBase], DialogueManager] = DialogueManager.default,
         ) -> Walkthrough:
    """Run the worked example on ``recording`` (see the module docstring)."""
    kb: KnowledgeBase | None = None
    turns: list[tuple[int, DialogueTurn]] = []
    for msg in recording.messages([SIM_GROUND_TRUTH, DIALOGUE]):
        if isinstance(msg.sample, GroundTruth) and kb is None:
            kb = kb_from_ground_truth(msg.sample)
        elif isinstance(msg.sample, DialogueTurn):
            turns.append((msg.log_ns, msg.sample))
    if kb is None:
        raise ReplayError(f"{', '.join(map(str, recording.paths))} has no {SIM_GROUND_TRUTH} "
                          "message: record a simulated session (kejia record --sim ...)")
    dm = manager(kb)
    exchanges: list[DialogueExchange] = []
    target: int | None = None
    for i, (log_ns, turn) in enumerate(turns):
        if turn.speaker != "user":
            continue
        reply = dm.turn(turn.text, turn.confidence)
        nxt = turns[i + 1][1] if i + 1 < len(turns) else None
        recorded = nxt.text if nxt is not None and nxt.speaker == "robot" else None
        exchanges.append(DialogueExchange(log_ns, turn, reply, recorded))
        if reply.goal is not None:
            target = reply.goal.object_id
    result = None
    if target is not None:
        result = plan(kb, target, goal)
        check_plan(kb, result)
    return Walkthrough(dict(recording.metadata.get("recording", {})), kb, tuple(exchanges),
                       result, goal)
