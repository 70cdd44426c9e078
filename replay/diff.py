"""``kejia diff A B``: two derived outputs compared topic by topic, message by message.

Two MCAP files are read with their embedded protobuf schemas (any protobuf MCAP works,
derived or recorded); per topic the messages are paired in log order and every field
that differs is named (``/plan message 1 at 3.301 s: steps[4].object: 2 -> 7``), as are
topics and messages present on one side only and differing log or publish times. Two
JSON summaries are compared with :func:`replay.golden.compare_summaries`.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from google.protobuf.json_format import MessageToDict
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from replay.errors import ReplayError
from replay.golden import compare_summaries, flat_differences, load_golden

__all__ = ["DiffError", "TopicMessages", "diff_files", "read_metadata", "read_topics"]


class DiffError(ReplayError):
    """An input of ``kejia diff`` that cannot be read."""


@dataclass(frozen=True, slots=True)
class TopicMessages:
    """The messages of one topic: (log ns, publish ns, decoded fields), in log order."""

    schema: str
    messages: tuple[tuple[int, int, dict[str, Any]], ...]


def read_metadata(path: Path) -> dict[str, dict[str, str]]:
    """The metadata records of an MCAP file, by name."""
    try:
        with open(path, "rb") as f:
            return {r.name: dict(r.metadata) for r in make_reader(f).iter_metadata()}
    except OSError as err:
        raise DiffError(f"cannot read {path}: {err.strerror}") from err
    except (McapError, ValueError, EOFError) as err:
        raise DiffError(f"{path} is not a readable MCAP file ({err})") from err


def _parsed(value: str) -> Any:
    try:
        return json.loads(value)
    except ValueError:
        return value


def read_topics(path: Path) -> tuple[dict[str, TopicMessages], int | None]:
    """Every topic of an MCAP file, decoded; and its time origin (the recording's start
    for a derived MCAP, else the first log time)."""
    out: dict[str, list[tuple[int, int, dict[str, Any]]]] = {}
    schemas: dict[str, str] = {}
    first: int | None = None
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for record in reader.iter_metadata():
                start = record.metadata.get("start_ns", "") if record.name == "replay" else ""
                if start.isdigit():
                    first = int(start)
            origin = first
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    log_time_order=True):
                fields = MessageToDict(decoded, preserving_proto_field_name=True)
                out.setdefault(channel.topic, []).append(
                    (message.log_time, message.publish_time, fields))
                schemas[channel.topic] = schema.name if schema is not None else ""
                if origin is None:
                    first = message.log_time if first is None else min(first, message.log_time)
    except OSError as err:
        raise DiffError(f"cannot read {path}: {err.strerror}") from err
    except (McapError, ValueError, EOFError) as err:
        raise DiffError(f"{path} is not a readable MCAP file ({err})") from err
    return {t: TopicMessages(schemas[t], tuple(m)) for t, m in sorted(out.items())}, first


def _mcap_differences(a: Path, b: Path) -> Iterator[str]:
    meta_a, meta_b = read_metadata(a), read_metadata(b)
    for name in sorted(set(meta_a) | set(meta_b)):
        ra = {k: _parsed(v) for k, v in meta_a.get(name, {}).items()}
        rb = {k: _parsed(v) for k, v in meta_b.get(name, {}).items()}
        for line in flat_differences(ra, rb):
            yield f"metadata {name}: {line}"
    ta, first = read_topics(a)
    tb, _ = read_topics(b)

    def at(ns: int) -> str:
        return f"{(ns - first) / 1e9:.3f} s" if first is not None else f"{ns} ns"

    for topic in sorted(set(ta) | set(tb)):
        if topic not in tb:
            yield f"{topic}: only in {a.name} ({len(ta[topic].messages)} messages)"
            continue
        if topic not in ta:
            yield f"{topic}: only in {b.name} ({len(tb[topic].messages)} messages)"
            continue
        ma, mb = ta[topic].messages, tb[topic].messages
        if ta[topic].schema != tb[topic].schema:
            yield f"{topic}: schema {ta[topic].schema} -> {tb[topic].schema}"
        if len(ma) != len(mb):
            yield f"{topic}: {len(ma)} messages -> {len(mb)} messages"
        for i in range(min(len(ma), len(mb))):
            (la, pa, fa), (lb, pb, fb) = ma[i], mb[i]
            head = f"{topic} message {i + 1} at {at(la)}"
            if la != lb:
                yield f"{head}: log time {la} -> {lb}"
            if pa != pb:
                yield f"{head}: publish time {pa} -> {pb}"
            for line in flat_differences(fa, fb):
                yield f"{head}: {line}"


def diff_files(a: str | Path, b: str | Path) -> list[str]:
    """The differences between two derived MCAP files or two JSON summaries."""
    pa, pb = Path(a), Path(b)
    json_a, json_b = pa.suffix.lower() == ".json", pb.suffix.lower() == ".json"
    if json_a != json_b:
        raise DiffError(f"cannot compare {pa} with {pb}: give two MCAP files or two JSON "
                        "summaries")
    if json_a:
        return compare_summaries(load_golden(pa), load_golden(pb))
    return list(_mcap_differences(pa, pb))
