"""Output sinks of the replay: one Protocol, a registry, three sinks.

- ``mcap`` (:class:`DerivedMcapSink`): the derived MCAP, on the input's time base (each
  message's log time is its input's log time, its publish time the input's capture
  time), topics of :data:`replay.messages.DERIVED_TOPICS`, written in the foreground
  with a fixed chunking so that equal outputs give equal bytes;
- ``summary`` (:class:`SummarySink`): the JSON summary (``kejia.replay/1``: transcript,
  groundings, plans, KB snapshots, configuration, synchronisation counts, topics not
  read); it holds no timings and no paths but file names, so it can be a golden file;
- ``row`` (:class:`RowSink`): one row per recording for batch tables (counts only; the
  batch adds status, digest and timings).

A sink gets every output as it is produced (:meth:`Sink.write`) and the run's
:class:`SinkContext` at the end (:meth:`Sink.close`), which returns the bytes it wrote
(for the digest) or ``b""``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import IO, Any, Protocol

from mcap_protobuf.schema import build_file_descriptor_set

from recorder.mcapfile import ChunkedMcapWriter, Compression
from replay.engine import ReplayResult
from replay.errors import ReplayError
from replay.messages import DERIVED_TOPICS, output_messages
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

__all__ = ["SINKS", "SUMMARY_FORMAT", "DerivedMcapSink", "RowSink", "Sink", "SinkContext",
           "SummarySink", "dumps_summary", "make_sink", "summary_dict"]

SUMMARY_FORMAT = "kejia.replay/1"


@dataclass(frozen=True, slots=True)
class SinkContext:
    """What a sink may say about the run besides the outputs."""

    recordings: tuple[str, ...]  # file names (no folders: runs elsewhere compare equal)
    config: Mapping[str, Any]
    result: ReplayResult
    start_ns: int | None


class Sink(Protocol):
    """Receives the outputs of one replay."""

    def write(self, output: Output) -> None: ...

    def close(self, context: SinkContext) -> bytes: ...


class DerivedMcapSink:
    """The derived MCAP written to ``stream`` (which it does not close)."""

    def __init__(self, stream: IO[bytes]) -> None:
        self._stream = stream
        self._start = stream.tell() if stream.seekable() else 0
        self._writer = ChunkedMcapWriter(stream, compression=Compression.ZSTD,
                                         chunk_size=1024 * 1024, chunk_duration_ns=10**12,
                                         zstd_level=3, library="kejia replay")
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        for topic, cls in DERIVED_TOPICS.items():
            schema = self._writer.register_schema(
                cls.DESCRIPTOR.full_name, "protobuf",
                build_file_descriptor_set(cls).SerializeToString(deterministic=True))
            self._channels[topic] = self._writer.register_channel(topic, "protobuf", schema)
            self._sequence[topic] = 0

    def write(self, output: Output) -> None:
        for topic, msg in output_messages(output):
            seq = self._sequence[topic]
            self._sequence[topic] = seq + 1
            self._writer.add_message(self._channels[topic], output.log_ns, output.stamp_ns,
                                     seq, msg.SerializeToString(deterministic=True))

    def close(self, context: SinkContext) -> bytes:
        self._writer.add_metadata("replay", {
            "format": SUMMARY_FORMAT, "recordings": json.dumps(list(context.recordings)),
            "start_ns": str(context.start_ns if context.start_ns is not None else ""),
            "config": json.dumps(context.config, sort_keys=True)})
        if context.result.metadata:
            self._writer.add_metadata("recording", dict(context.result.metadata))
        self._writer.finish()
        return b""


def _turns(outputs: list[Output]) -> list[dict[str, Any]]:
    turns: list[dict[str, Any]] = []
    parses: dict[tuple[int, int], ParseOutput] = {}
    groundings: dict[tuple[int, int], GroundingOutput] = {}
    for o in outputs:
        if isinstance(o, ParseOutput):
            parses[(o.log_ns, o.turn)] = o
        elif isinstance(o, GroundingOutput):
            groundings[(o.log_ns, o.turn)] = o
        elif isinstance(o, DialogueOutput):
            entry = o.to_json_dict()
            key = (o.log_ns, o.turn)
            p, g = parses.get(key), groundings.get(key)
            entry["parse_score"] = None if p is None else round(p.score, 6)
            entry["grounding"] = None if g is None else list(g.object_ids)
            entry["recorded_reply"] = None
            turns.append(entry)
        elif isinstance(o, RecordedTurn) and turns and turns[-1]["recorded_reply"] is None:
            turns[-1]["recorded_reply"] = o.text
    return turns


def summary_dict(outputs: list[Output], context: SinkContext) -> dict[str, Any]:
    """The JSON summary of a replay (see the module docstring and ``docs/replay.md``)."""
    result = context.result
    return {
        "format": SUMMARY_FORMAT,
        "recordings": list(context.recordings),
        "start_ns": context.start_ns,
        "metadata": dict(sorted(result.metadata.items())),
        "config": context.config,
        "messages": result.messages,
        "sync": None if result.sync is None else result.sync.to_json_dict(),
        "topics_not_read": dict(result.unused_topics),
        "unknown_topics": dict(result.unknown_topics),
        "kbs": [o.to_json_dict() for o in outputs if isinstance(o, KBOutput)],
        "turns": _turns(outputs),
        "plans": [o.to_json_dict() for o in outputs if isinstance(o, PlanOutput)],
        "skips": [o.to_json_dict() for o in outputs if isinstance(o, SkipOutput)],
    }


def dumps_summary(summary: Mapping[str, Any]) -> bytes:
    """The summary's bytes: indented, keys in their order, UTF-8, a final newline."""
    return (json.dumps(summary, indent=1, ensure_ascii=False) + "\n").encode("utf-8")


class SummarySink:
    """The JSON summary; written to ``stream`` when one is given, kept in :attr:`summary`."""

    def __init__(self, stream: IO[bytes] | None = None) -> None:
        self._stream = stream
        self._outputs: list[Output] = []
        self.summary: dict[str, Any] | None = None

    def write(self, output: Output) -> None:
        self._outputs.append(output)

    def close(self, context: SinkContext) -> bytes:
        self.summary = summary_dict(self._outputs, context)
        data = dumps_summary(self.summary)
        if self._stream is not None:
            self._stream.write(data)
        return data


class RowSink:
    """Counts for the batch table: turns, groundings, plans and their lengths, skips."""

    def __init__(self) -> None:
        self.row: dict[str, Any] = {"turns": 0, "groundings": 0, "unique_groundings": 0,
                                    "kbs": 0, "plans": 0, "plan_lengths": [], "skips": 0}

    def write(self, output: Output) -> None:
        row = self.row
        if isinstance(output, DialogueOutput):
            row["turns"] += 1
        elif isinstance(output, GroundingOutput):
            row["groundings"] += 1
            row["unique_groundings"] += output.status == "unique"
        elif isinstance(output, KBOutput):
            row["kbs"] += 1
        elif isinstance(output, PlanOutput):
            row["plans"] += 1
            row["plan_lengths"].append(-1 if output.plan is None else len(output.plan))
        elif isinstance(output, SkipOutput):
            row["skips"] += 1

    def close(self, context: SinkContext) -> bytes:
        sync = context.result.sync
        self.row["messages"] = context.result.messages
        self.row["frames"] = None if sync is None else sync.frames
        return b""


def _rerun_sink(*args: Any) -> Sink:
    from replay.rerun_sink import RerunSink  # rerun is loaded only when asked for

    return RerunSink(*args)


SINKS: dict[str, Callable[..., Sink]] = {"mcap": DerivedMcapSink, "summary": SummarySink,
                                         "row": RowSink, "rerun": _rerun_sink}
"""Sink name -> factory (a binary stream for ``mcap``, optionally for ``summary``; a
``rerun.RecordingStream`` for ``rerun``, :mod:`replay.rerun_sink`)."""


def make_sink(name: str, *args: Any) -> Sink:
    try:
        factory = SINKS[name]
    except KeyError as err:
        raise ReplayError(f"unknown sink {name!r} (known: {', '.join(SINKS)})") from err
    return factory(*args)
