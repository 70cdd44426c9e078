"""Pure computation on in-memory types: perception, language, grounding, dialogue, planning.

Nothing in this package reads or writes logs, talks to rerun or knows about the CLI.
The main verbs and records are importable from here::

    from pipeline import KnowledgeBase, SemanticParser, ground, DialogueManager, plan

    kb = KnowledgeBase.loads(text)
    best = SemanticParser.default().parse("the drink to the right of a food")[0]
    ground(best.lf, kb)                     # frozenset({4})
    DialogueManager.default(kb).turn("I want food").text

They are loaded on first use (so that ``import pipeline.errors`` stays cheap); the
subpackages (:mod:`pipeline.language`, :mod:`pipeline.dialogue`, :mod:`pipeline.planning`,
:mod:`pipeline.perception`) export more.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from pipeline.errors import KBError, PipelineError

if TYPE_CHECKING:
    from pipeline.dialogue import DialogueManager, DialogueState, FetchGoal, Reply, RobotAct
    from pipeline.grounding import FreeVariableError, Grounder, GroundingError, ground
    from pipeline.kb import KnowledgeBase, Relation
    from pipeline.language import (
        LanguageError,
        Parse,
        SemanticParser,
        Term,
        UserAct,
        format_lf,
        lf_equal,
        parse_lf,
    )
    from pipeline.perception import build_kb
    from pipeline.planning import Plan, PlanningError, plan

# Public name -> the module that defines it (imported on first access).
_LAZY: dict[str, str] = {
    "KnowledgeBase": "pipeline.kb",
    "Relation": "pipeline.kb",
    "LanguageError": "pipeline.language",
    "Parse": "pipeline.language",
    "SemanticParser": "pipeline.language",
    "Term": "pipeline.language",
    "UserAct": "pipeline.language",
    "format_lf": "pipeline.language",
    "lf_equal": "pipeline.language",
    "parse_lf": "pipeline.language",
    "FreeVariableError": "pipeline.grounding",
    "Grounder": "pipeline.grounding",
    "GroundingError": "pipeline.grounding",
    "ground": "pipeline.grounding",
    "DialogueManager": "pipeline.dialogue",
    "DialogueState": "pipeline.dialogue",
    "FetchGoal": "pipeline.dialogue",
    "Reply": "pipeline.dialogue",
    "RobotAct": "pipeline.dialogue",
    "build_kb": "pipeline.perception",
    "Plan": "pipeline.planning",
    "PlanningError": "pipeline.planning",
    "plan": "pipeline.planning",
}

__all__ = [
    "DialogueManager",
    "DialogueState",
    "FetchGoal",
    "FreeVariableError",
    "Grounder",
    "GroundingError",
    "KBError",
    "KnowledgeBase",
    "LanguageError",
    "Parse",
    "PipelineError",
    "Plan",
    "PlanningError",
    "Relation",
    "Reply",
    "RobotAct",
    "SemanticParser",
    "Term",
    "UserAct",
    "build_kb",
    "format_lf",
    "ground",
    "lf_equal",
    "parse_lf",
    "plan",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'pipeline' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
