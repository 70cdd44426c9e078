"""The replay's outputs: one typed record per thing a stage derived, stamped with log time.

Every record carries ``log_ns``, the log time of the input it came from (a Kinect frame,
a ground-truth frame, a user turn), and ``stamp_ns``, that input's capture time; never
the wall clock. Sinks (:mod:`replay.sinks`) write them; :meth:`to_json_dict` is the form
of the JSON summary (``docs/replay.md``), free of timings so that it can be golden.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pipeline.dialogue import Reply
from pipeline.kb import KnowledgeBase
from pipeline.planning import Goal, Plan, SolverStats

__all__ = [
    "DialogueOutput",
    "GroundingOutput",
    "KBOutput",
    "Output",
    "ParseOutput",
    "PlanOutput",
    "RecordedTurn",
    "SkipOutput",
    "solver_counts",
]


@dataclass(frozen=True, slots=True)
class KBOutput:
    """A knowledge base computed by the KB source from one observation."""

    log_ns: int
    stamp_ns: int
    source: str
    kb: KnowledgeBase

    def to_json_dict(self) -> dict[str, Any]:
        return {"log_ns": self.log_ns, "stamp_ns": self.stamp_ns, "source": self.source,
                "kb": self.kb.to_json_dict()}


@dataclass(frozen=True, slots=True)
class ParseOutput:
    """The best parse of a user turn (``ok`` false: no parse)."""

    log_ns: int
    stamp_ns: int
    turn: int
    utterance: str
    lf_text: str
    derivation: str
    score: float
    act: str
    ok: bool

    def to_json_dict(self) -> dict[str, Any]:
        return {"log_ns": self.log_ns, "turn": self.turn, "utterance": self.utterance,
                "lf": self.lf_text if self.ok else None, "act": self.act if self.ok else None,
                "score": round(self.score, 6), "ok": self.ok}


@dataclass(frozen=True, slots=True)
class GroundingOutput:
    """The objects a turn's logical form denotes in the KB of that turn."""

    log_ns: int
    stamp_ns: int
    turn: int
    lf_text: str
    object_ids: tuple[int, ...]

    @property
    def status(self) -> str:
        n = len(self.object_ids)
        return "empty" if n == 0 else "unique" if n == 1 else "ambiguous"

    def to_json_dict(self) -> dict[str, Any]:
        return {"log_ns": self.log_ns, "turn": self.turn, "lf": self.lf_text,
                "object_ids": list(self.object_ids), "status": self.status}


@dataclass(frozen=True, slots=True)
class DialogueOutput:
    """A user turn and the dialogue manager's reply; ``kb_log_ns`` names the KB used."""

    log_ns: int
    stamp_ns: int
    user: str
    confidence: float
    reply: Reply
    kb: KnowledgeBase
    kb_log_ns: int

    @property
    def turn(self) -> int:
        return self.reply.turn

    def to_json_dict(self) -> dict[str, Any]:
        return {"log_ns": self.log_ns, "asr_confidence": self.confidence,
                "kb_log_ns": self.kb_log_ns, **self.reply.to_json_dict(self.kb)}


@dataclass(frozen=True, slots=True)
class RecordedTurn:
    """A robot line as it was recorded (kept beside the replies given now)."""

    log_ns: int
    stamp_ns: int
    speaker: str
    text: str

    def to_json_dict(self) -> dict[str, Any]:
        return {"log_ns": self.log_ns, "speaker": self.speaker, "text": self.text}


def solver_counts(stats: SolverStats | None) -> dict[str, Any] | None:
    """The deterministic part of the solver statistics (no times)."""
    if stats is None:
        return None
    data = stats.to_json_dict()
    return {k: v for k, v in data.items() if not k.endswith("_time_s")}


@dataclass(frozen=True, slots=True)
class PlanOutput:
    """The plan for a confirmed fetch goal, or why there is none (``error``)."""

    log_ns: int
    stamp_ns: int
    turn: int
    target: int
    goal: Goal
    plan: Plan | None
    error: str | None = None

    def to_json_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"log_ns": self.log_ns, "turn": self.turn, "target": self.target,
                               "goal": self.goal.value}
        if self.plan is not None:
            out["plan"] = str(self.plan)
            out["steps"] = [str(s) for s in self.plan.steps]
            out["stats"] = solver_counts(self.plan.stats)
        out["error"] = self.error
        return out


@dataclass(frozen=True, slots=True)
class SkipOutput:
    """A stage that could not run on an input, and why."""

    log_ns: int
    stamp_ns: int
    stage: str
    reason: str

    def to_json_dict(self) -> dict[str, Any]:
        return {"log_ns": self.log_ns, "stage": self.stage, "reason": self.reason}


Output = (KBOutput | ParseOutput | GroundingOutput | DialogueOutput | RecordedTurn | PlanOutput
          | SkipOutput)
