"""The deterministic replay engine: recordings through KB source, language, dialogue, planning.

:func:`run_replay` reads an open recording with a :class:`~replay.player.Player` and
drives the stages in one order that depends on the messages alone:

1. the KB source's observations (synchronised Kinect frames for ``perception``, ground
   truth frames for ``ground-truth``) and the recorded dialogue turns are *events*, keyed
   by their log time; an event is handled once the stream has passed it by the
   synchroniser's look-ahead (or at the end), events of equal time in the order
   observation before turn, then the order they were read;
2. the :class:`~replay.kbsource.Schedule` decides which observations become KBs (default:
   the latest one before each user turn); a KB that differs from the last is an output;
3. each user turn is parsed, its logical form grounded in the current KB, and the
   dialogue manager replies (its state carries over when the KB changes); a reply that
   confirms an object asks the planner for a plan, checked by the validator.

Every output (:mod:`replay.outputs`) carries the log time of its input; nothing reads the
wall clock, so the outputs are the same at every rate and with any number of workers.
"""

from __future__ import annotations

import hashlib
import heapq
import json
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from pipeline.dialogue import DialogueManager
from pipeline.errors import PipelineError
from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase
from pipeline.language.parser import SemanticParser
from pipeline.planning import Goal, PlannerConfig, check_plan, make_planner
from pipeline.planning.errors import PlanningError
from recorder.logformat import DECODERS
from recorder.samples import DialogueTurn
from recorder.topics import DIALOGUE, KINECT_DEPTH, TOPICS
from replay.errors import ReplayError
from replay.kbsource import (
    DEFAULT_KB_SOURCE,
    DEFAULT_SCHEDULE,
    KBSource,
    Observation,
    make_kb_source,
    make_schedule,
)
from replay.outputs import (
    DialogueOutput,
    GroundingOutput,
    KBOutput,
    Output,
    ParseOutput,
    PlanOutput,
    RecordedTurn,
    SkipOutput,
)
from replay.player import Player, Window
from replay.reader import Recording
from replay.sync import SyncConfig, SyncedFrame, Synchroniser, SyncStats

__all__ = ["OutputSink", "ReplayConfig", "ReplayResult", "planner_config", "run_replay"]


class OutputSink(Protocol):
    """Where outputs go as they are produced (see :mod:`replay.sinks`)."""

    def write(self, output: Output) -> None: ...


@dataclass(frozen=True, slots=True)
class ReplayConfig:
    """What a replay runs; :meth:`to_json_dict` is recorded beside every output.

    ``parser`` ``None`` is the seed-lexicon parser; ``parser_name`` says where a custom
    one came from (its content is identified by a SHA-256 in the JSON form).
    """

    kb_source: str = DEFAULT_KB_SOURCE
    schedule: str = DEFAULT_SCHEDULE
    every_n: int = 1
    sync: SyncConfig = field(default_factory=SyncConfig)
    goal: Goal = Goal.GIVE
    planner: str = "asp"
    planner_config: PlannerConfig = field(default_factory=PlannerConfig)
    window: Window = field(default_factory=Window)
    topics: frozenset[str] | None = None
    min_confidence: float = 0.0
    parser: SemanticParser | None = field(default=None, compare=False, repr=False)
    parser_name: str = "seed lexicon"
    kb_source_options: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        from pipeline.planning import PLANNERS
        from replay.kbsource import KB_SOURCES, SCHEDULES

        for what, value, known in (("KB source", self.kb_source, KB_SOURCES),
                                   ("schedule", self.schedule, SCHEDULES),
                                   ("planner", self.planner, PLANNERS)):
            if value not in known:
                raise ReplayError(f"unknown {what} {value!r} (known: {', '.join(known)})")
        if self.every_n < 1:
            raise ReplayError(f"--every must be >= 1, not {self.every_n}")
        if not 0 <= self.min_confidence <= 1:
            raise ReplayError(f"min_confidence must be in 0..1, not {self.min_confidence}")

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any], parser: SemanticParser | None = None
                       ) -> ReplayConfig:
        """The configuration of :meth:`to_json_dict` (a golden file's ``config``); the parser
        is ``parser`` (default: the seed lexicon), its digest is not checked here."""
        try:
            window = data.get("window") or {}
            topics = data.get("topics")
            return cls(
                kb_source=str(data.get("kb_source", DEFAULT_KB_SOURCE)),
                schedule=str(data.get("schedule", DEFAULT_SCHEDULE)),
                every_n=int(data.get("every_n", 1)),
                sync=SyncConfig(**dict(data.get("sync") or {})),
                goal=Goal(data.get("goal", Goal.GIVE.value)),
                planner=str(data.get("planner", "asp")),
                planner_config=PlannerConfig(**dict(data.get("planner_config") or {})),
                window=Window(window.get("from_s"), window.get("to_s")),
                topics=None if topics is None else frozenset(topics),
                min_confidence=float(data.get("min_confidence", 0.0)),
                parser=parser,
                parser_name=str((data.get("parser") or {}).get("name", "seed lexicon")))
        except (TypeError, ValueError, PlanningError) as err:
            raise ReplayError(f"not a replay configuration: {err}") from err

    def make_parser(self) -> SemanticParser:
        return self.parser if self.parser is not None else SemanticParser.default()

    def to_json_dict(self, parser: SemanticParser | None = None) -> dict[str, Any]:
        """The JSON form; ``parser`` is :meth:`make_parser`'s result when already built."""
        parser = parser or self.make_parser()
        model = json.dumps(parser.to_json_dict(), sort_keys=True, ensure_ascii=False)
        planner_cfg = {k: getattr(self.planner_config, k)
                       for k in self.planner_config.__dataclass_fields__}
        return {
            "kb_source": self.kb_source, "schedule": self.schedule,
            "every_n": self.every_n, "sync": self.sync.to_json_dict(),
            "goal": self.goal.value, "planner": self.planner,
            "planner_config": planner_cfg if self.planner == "asp" else {},
            "window": self.window.to_json_dict(),
            "topics": None if self.topics is None else sorted(self.topics),
            "min_confidence": self.min_confidence,
            "parser": {"name": self.parser_name,
                       "lexicon_entries": len(parser.to_json_dict().get("lexicon", [])),
                       "sha256": hashlib.sha256(model.encode()).hexdigest()},
        }


@dataclass(slots=True)
class ReplayResult:
    """Everything a replay produced, in production order, and what it read."""

    outputs: list[Output]
    sync: SyncStats | None
    messages: int
    unused_topics: dict[str, int]
    unknown_topics: dict[str, str]
    metadata: Mapping[str, str]
    start_ns: int | None = None
    config: Mapping[str, Any] = field(default_factory=dict)

    def of(self, kind: type) -> list[Any]:
        return [o for o in self.outputs if isinstance(o, kind)]


_OBSERVATION, _TURN = 0, 1


@dataclass(slots=True)
class _Dialogue:
    """The dialogue stages of one replay."""

    config: ReplayConfig
    emit: Callable[[Output], None]
    parser: SemanticParser
    manager: DialogueManager | None = None
    kb: KnowledgeBase | None = None
    kb_log_ns: int = 0
    turn: int = 0

    def set_kb(self, kb: KnowledgeBase, log_ns: int) -> None:
        if self.manager is None:
            self.manager = DialogueManager(self.parser, kb,
                                           min_confidence=self.config.min_confidence)
        elif kb != self.manager.kb:
            old = self.manager
            self.manager = DialogueManager(self.parser, kb, old.templates, old.state,
                                           old.history, self.config.min_confidence)
        self.kb, self.kb_log_ns = kb, log_ns

    def user_turn(self, log_ns: int, turn: DialogueTurn, no_kb_reason: str) -> None:
        self.turn += 1
        if self.manager is None or self.kb is None:
            self.emit(SkipOutput(log_ns, turn.capture_ns, "dialogue",
                                 f"turn {self.turn} ({turn.text!r}): {no_kb_reason}"))
            return
        dm, kb = self.manager, self.kb
        number = dm.state.turns + 1
        parse = dm.best_parse(turn.text)
        act = "" if parse is None else str(getattr(parse.act, "value", parse.act))
        self.emit(ParseOutput(log_ns, turn.capture_ns, number, turn.text,
                              parse.lf_text if parse else "",
                              str(parse.derivation) if parse else "",
                              parse.score if parse else 0.0, act, parse is not None))
        if parse is not None:
            try:
                ids = tuple(sorted(Grounder(kb).ground(parse.lf)))
            except PipelineError as err:
                self.emit(SkipOutput(log_ns, turn.capture_ns, "grounding", str(err)))
            else:
                self.emit(GroundingOutput(log_ns, turn.capture_ns, number, parse.lf_text, ids))
        reply = dm.turn(turn.text, turn.confidence)
        self.emit(DialogueOutput(log_ns, turn.capture_ns, turn.text, turn.confidence, reply,
                                 kb, self.kb_log_ns))
        goals = reply.goals or ((reply.goal,) if reply.goal is not None else ())
        scene = kb
        for goal in goals:  # several referents ("all the drinks behind the can"): in turn
            out = self._plan(log_ns, turn.capture_ns, number, scene, goal.object_id)
            self.emit(out)
            if out.plan is None:
                break  # the later fetches depend on this one
            # the paper's mode puts what it clears away off the table: the next fetch
            # plans on the table without them and without the object handed over
            scene = _without(scene, {goal.object_id, *out.plan.moved})

    def _plan(self, log_ns: int, stamp_ns: int, number: int, kb: KnowledgeBase,
              target: int) -> PlanOutput:
        cfg = self.config
        try:
            planner = (make_planner(cfg.planner, config=cfg.planner_config)
                       if cfg.planner == "asp" else make_planner(cfg.planner))
            result = planner.plan(kb, target, cfg.goal)
            check_plan(kb, result)
        except PlanningError as err:
            return PlanOutput(log_ns, stamp_ns, number, target, cfg.goal, None, str(err))
        return PlanOutput(log_ns, stamp_ns, number, target, cfg.goal, result)


class _Engine:
    def __init__(self, recording: Recording, config: ReplayConfig, sinks: Iterable[OutputSink],
                 tick: Callable[[int], None] | None, rate: float | None,
                 source: KBSource | None, read_ahead: int = 0) -> None:
        self.recording = recording
        self.config = config
        self.sinks = list(sinks)
        self.tick = tick
        self.rate = rate
        self.read_ahead = read_ahead
        self.outputs: list[Output] = []
        self.source = source or make_kb_source(config.kb_source,
                                               **dict(config.kb_source_options))
        self.schedule = make_schedule(config.schedule, config.every_n)
        self.sync = Synchroniser(config.sync) if self.source.synchronised else None
        parser = config.make_parser()
        self.config_json = config.to_json_dict(parser)
        self.dialogue = _Dialogue(config, self._emit, parser)
        self.events: list[tuple[int, int, int, Any]] = []
        self.seq = 0
        self.index = 0
        self.latest: Observation | None = None
        self.used: Observation | None = None
        self.seen: dict[str, int] = {}

    def _emit(self, output: Output) -> None:
        self.outputs.append(output)
        for sink in self.sinks:
            sink.write(output)

    def _push(self, key: int, kind: int, payload: Any) -> None:
        heapq.heappush(self.events, (key, kind, self.seq, payload))
        self.seq += 1

    def _drain(self, until: int | None) -> None:
        # strictly before ``until``: messages of that very log time may still come
        while self.events and (until is None or self.events[0][0] < until):
            key, kind, _, payload = heapq.heappop(self.events)
            if kind == _OBSERVATION:
                self._observe(payload)
            else:
                self._turn(key, payload)

    # ------------------------------------------------------------------ KB
    def _observe(self, obs: Observation) -> None:
        if self.schedule.on_observation(self.index, obs, self.used, self.source):
            self._compute(obs)
        self.index += 1
        self.latest = obs

    def _compute(self, obs: Observation) -> None:
        self.used = obs
        try:
            kb = self.source.compute(obs)
        except (PipelineError, ReplayError) as err:
            self._emit(SkipOutput(obs.log_ns, obs.stamp_ns, self.source.name, str(err)))
            return
        if self.dialogue.kb is None or kb != self.dialogue.kb:
            self._emit(KBOutput(obs.log_ns, obs.stamp_ns, self.source.name, kb))
        self.dialogue.set_kb(kb, obs.log_ns)

    def _turn(self, log_ns: int, turn: DialogueTurn) -> None:
        if turn.speaker != "user":
            self._emit(RecordedTurn(log_ns, turn.capture_ns, turn.speaker, turn.text))
            return
        latest = self.latest
        if latest is not None and latest is not self.used and self.schedule.at_turn(
                latest, self.used, self.source):
            self._compute(latest)
        self.dialogue.user_turn(log_ns, turn, self._no_kb_reason())

    def _no_kb_reason(self) -> str:
        missing = [t for t in sorted(self.source.topics) if not self.seen.get(t)]
        name = self.source.name
        if self.latest is None and self.sync is not None and not self.seen.get(KINECT_DEPTH):
            return f"no knowledge base: {name} skipped, the recording has no {KINECT_DEPTH}"
        if self.latest is None:
            return (f"no knowledge base yet: {name} has had no input before this turn"
                    + (f" (nothing on {', '.join(missing)})" if missing else ""))
        return f"no knowledge base: {name} failed on every input so far"

    # ------------------------------------------------------------------ the loop
    def run(self) -> ReplayResult:
        cfg = self.config
        wanted = self.source.topics | {DIALOGUE}
        topics = wanted if cfg.topics is None else wanted & frozenset(cfg.topics)
        player = Player(self.recording, topics=topics, window=cfg.window, rate=self.rate,
                        read_ahead=self.read_ahead)
        horizon = cfg.sync.lookahead_ns if self.sync is not None else 0
        count = last = 0
        for msg in player:
            count += 1
            last = msg.log_ns
            if self.tick is not None:
                self.tick(1)
            self.seen[msg.topic] = self.seen.get(msg.topic, 0) + 1
            if msg.topic == DIALOGUE and isinstance(msg.sample, DialogueTurn):
                self._push(msg.log_ns, _TURN, msg.sample)
            elif self.sync is not None:
                for frame in self.sync.feed(msg):
                    self._push_frame(frame)
            else:
                obs = self.source.observation(msg.topic, msg.sample, msg.log_ns)
                if obs is not None:
                    self._push(obs.log_ns, _OBSERVATION, obs)
            self._drain(msg.log_ns - horizon)
        if self.sync is not None:
            for frame in self.sync.finish():
                self._push_frame(frame)
        self._drain(None)
        if self.latest is None:
            reason = self._no_kb_reason().removeprefix("no knowledge base: ")
            if self.sync is not None and not self.seen.get(KINECT_DEPTH):
                reason = (f"{self.source.name} skipped: the recording has no {KINECT_DEPTH} "
                          "messages (RGB-D frames are needed)")
            self._emit(SkipOutput(last, last, self.source.name, reason))
        note = getattr(self.source, "library_note", None)
        if note:
            self._emit(SkipOutput(last, last, "recognition", note))
        unused, unknown = _other_topics(player, topics, self.recording.skipped)
        meta = self.recording.metadata.get("recording", {})
        return ReplayResult(self.outputs, self.sync.stats if self.sync else None, count,
                            unused, unknown, dict(meta), player.start_ns, self.config_json)

    def _push_frame(self, frame: SyncedFrame) -> None:
        self._push(frame.log_ns, _OBSERVATION, Observation(frame.log_ns, frame.stamp_ns, frame))


def _other_topics(player: Player, read: frozenset[str], skipped: Mapping[str, int]
                  ) -> tuple[dict[str, int], dict[str, str]]:
    """Topics not read: of the KeJia log format but not needed (with their message counts),
    and not of the log format (with their schemas): those of other robots and tools."""
    unused: dict[str, int] = {}
    unknown: dict[str, str] = {}
    summary = player.summary
    if summary is None:
        return unused, {t: "?" for t in sorted(skipped)}
    for topic, n in summary.counts.items():
        schema = summary.schemas.get(topic, "")
        if topic in read and schema in DECODERS:
            continue
        if topic in TOPICS and schema in DECODERS:
            unused[topic] = n
        elif TOPICS.get(topic) is None or TOPICS[topic].mirror_of is None:
            unknown[topic] = schema or "(no schema)"
    return unused, unknown


def run_replay(recording: Recording, config: ReplayConfig | None = None, *,
               sinks: Iterable[OutputSink] = (), tick: Callable[[int], None] | None = None,
               rate: float | None = None, source: KBSource | None = None,
               read_ahead: int = 0) -> ReplayResult:
    """Replay ``recording`` (see the module docstring); ``tick(n)`` reports messages read,
    ``rate`` paces reading at that factor of real time, ``read_ahead`` decodes that many
    messages ahead on a second thread (outputs depend on neither); ``source`` overrides the
    configured KB source (e.g. a perception source with a custom library)."""
    return _Engine(recording, config or ReplayConfig(), sinks, tick, rate, source,
                   read_ahead).run()


def planner_config(options: Iterable[str]) -> PlannerConfig:
    """A :class:`PlannerConfig` from ``KEY=VALUE`` texts (``prune=false``, ``max_horizon=9``)."""
    fields = PlannerConfig.__dataclass_fields__
    values: dict[str, Any] = {}
    for item in options:
        key, sep, text = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or key not in fields:
            raise ReplayError(f"planner option {item!r} is not KEY=VALUE with KEY one of "
                              f"{', '.join(fields)}")
        default = getattr(PlannerConfig(), key)
        raw = text.strip().lower()
        try:
            if raw in ("none", "null"):
                values[key] = None
            elif isinstance(default, bool):
                if raw not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(text)
                values[key] = raw in ("true", "1", "yes")
            elif key in ("max_horizon", "threads"):
                values[key] = int(raw)
            else:
                values[key] = float(raw)
        except ValueError as err:
            raise ReplayError(f"planner option {key}: {text!r} is not a valid value "
                              f"(default {default!r})") from err
    try:
        return PlannerConfig(**values)
    except PlanningError as err:
        raise ReplayError(f"planner options: {err}") from err


def _without(kb: KnowledgeBase, gone: set[int]) -> KnowledgeBase:
    """``kb`` without the objects ``gone`` and their relations."""
    from pipeline.kb import Relation

    keep = [o for o in kb.objects if o.id not in gone]
    relations = {r: [(x, y) for x, y in kb.pairs(r) if x not in gone and y not in gone]
                 for r in Relation}
    return KnowledgeBase.create(keep, relations)
