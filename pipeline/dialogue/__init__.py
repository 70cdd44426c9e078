"""The dialogue manager: candidate sets across turns, clarifying questions, fetch goals.

See :mod:`pipeline.dialogue.manager` (state, transitions, :class:`DialogueManager`),
:mod:`pipeline.dialogue.replies` (reply templates, numbers, plurals, LF descriptions),
:mod:`pipeline.dialogue.clarify` (asking about unknown words and learning them) and
:mod:`pipeline.dialogue.questions` (counting and yes/no answers, several referents, sets
the KB cannot decide).
"""

from pipeline.dialogue.clarify import LearnedWord, PendingWord, category_options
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
    "LearnedWord",
    "PendingWord",
    "Reply",
    "ReplyTemplates",
    "RobotAct",
    "category_options",
    "combine_queries",
    "describe",
    "step",
    "yes_no",
]
