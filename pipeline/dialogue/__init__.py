"""The dialogue manager: candidate sets across turns, clarifying questions, fetch goals.

See :mod:`pipeline.dialogue.manager` (state, transitions, :class:`DialogueManager`) and
:mod:`pipeline.dialogue.replies` (reply templates, numbers, plurals, LF descriptions).
"""

from pipeline.dialogue.manager import (
    Answer,
    DialogueManager,
    DialogueState,
    FetchGoal,
    GroundFn,
    Reply,
    RobotAct,
    combine_queries,
    step,
    yes_no,
)
from pipeline.dialogue.replies import ReplyTemplates, describe

__all__ = [
    "Answer",
    "DialogueManager",
    "DialogueState",
    "FetchGoal",
    "GroundFn",
    "Reply",
    "ReplyTemplates",
    "RobotAct",
    "combine_queries",
    "describe",
    "step",
    "yes_no",
]
