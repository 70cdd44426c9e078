"""``kejia import BAG -o OUT.mcap``: ROS 1 and ROS 2 bags into the KeJia log format.

Bags are read with ``rosbags`` (ROS 1 ``.bag``; ROS 2 folders in sqlite3 or MCAP storage,
through :class:`rosbags.highlevel.AnyReader`). A topic mapping (:class:`TopicMap`, a YAML
file; the default is ``replay/bagmap.yaml``, documented in ``docs/replay.md``) says which
ROS topic becomes which KeJia topic; the message type decides the conversion, which
:mod:`recorder.rosmsg` does (shared with the live ROS 2 source of ``kejia record``):
images, compressed images, camera infos, laser scans, transforms and strings (dialogue).

The log time of every message is the bag's receive time, the capture time its header
stamp (the receive time when the stamp is zero). Topics not in the mapping, and mapped
topics of a type the mapping cannot convert, are listed in the :class:`ImportReport` and
skipped. The output is written through :func:`recorder.atomic.atomic_output`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from mcap_protobuf.schema import build_file_descriptor_set

from recorder.atomic import atomic_output
from recorder.logformat import MESSAGE_CLASSES, LogFormatError, channel_metadata, serialize
from recorder.mcapfile import ChunkedMcapWriter, Compression
from recorder.rosmsg import CONVERTERS, TARGET_TYPES, TopicRule, stamp_ns
from recorder.samples import Sample
from recorder.topics import TOPICS
from replay.errors import ReplayError

__all__ = ["CONVERTERS", "BagImportError", "ImportReport", "TopicMap", "TopicRule",
           "import_bag"]


class BagImportError(ReplayError):
    """A bag or a topic mapping that cannot be read."""


@dataclass(frozen=True, slots=True)
class TopicMap:
    """ROS topic -> :class:`TopicRule`; :meth:`loads` reads the YAML form."""

    rules: Mapping[str, TopicRule]

    @classmethod
    def default(cls) -> TopicMap:
        text = resources.files("replay").joinpath("bagmap.yaml").read_text(encoding="utf-8")
        return cls.loads(text, "the default topic mapping")

    @classmethod
    def loads(cls, text: str, name: str = "topic mapping") -> TopicMap:
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as err:
            raise BagImportError(f"{name} is not valid YAML: {err}") from err
        topics = data.get("topics") if isinstance(data, dict) else None
        if not isinstance(topics, dict):
            raise BagImportError(f"{name} needs a 'topics' mapping of ROS topic -> KeJia topic")
        rules: dict[str, TopicRule] = {}
        for ros, value in topics.items():
            where = f"{name}: topics.{ros}"
            if isinstance(value, str):
                rule = TopicRule(value)
            elif isinstance(value, dict) and isinstance(value.get("topic"), str):
                speaker = str(value.get("speaker", "user"))
                if speaker not in ("user", "robot"):
                    raise BagImportError(f"{where}.speaker must be user or robot, not {speaker!r}")
                try:
                    conf = float(value.get("confidence", 1.0))
                except (TypeError, ValueError) as err:
                    raise BagImportError(f"{where}.confidence must be a number") from err
                rule = TopicRule(value["topic"], speaker, conf)
            else:
                raise BagImportError(f"{where} must be a KeJia topic or {{topic: ..., "
                                     "speaker: ...}")
            if rule.topic not in TOPICS or TOPICS[rule.topic].sample_type is None:
                known = ", ".join(t for t, s in TOPICS.items() if s.sample_type is not None)
                raise BagImportError(f"{where}: {rule.topic!r} is not a recorded KeJia topic "
                                     f"(known: {known})")
            rules[str(ros)] = rule
        return cls(rules)


@dataclass(slots=True)
class ImportReport:
    """What an import wrote and skipped."""

    output: Path
    written: dict[str, int] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)  # ROS topic -> type and why
    failed: dict[str, str] = field(default_factory=dict)   # ROS topic -> first error

    def lines(self) -> list[str]:
        total = sum(self.written.values())
        out = [f"wrote {total} message{'s' if total != 1 else ''} to {self.output}"]
        out += [f"  {t}: {n}" for t, n in sorted(self.written.items())]
        if self.skipped:
            out.append(f"skipped {len(self.skipped)} topic{'s' if len(self.skipped) != 1 else ''}"
                       " (not in the topic mapping, or of a type it cannot convert):")
            out += [f"  {t}: {why}" for t, why in sorted(self.skipped.items())]
        for t, err in sorted(self.failed.items()):
            out.append(f"  messages of {t} not converted: {err}")
        return out


# ---------------------------------------------------------------------- the import
class _Writer:
    def __init__(self, stream: Any, metadata: Mapping[str, str]) -> None:
        self.mcap = ChunkedMcapWriter(stream, compression=Compression.ZSTD,
                                      library="kejia import")
        self.mcap.add_metadata("recording", dict(metadata))
        self.channels: dict[tuple[str, str], int] = {}
        self.schemas: dict[str, int] = {}
        self.sequence: dict[str, int] = {}

    def write(self, topic: str, sample: Sample, log_ns: int) -> None:
        cls, parts = serialize(sample)
        schema = cls.DESCRIPTOR.full_name
        if schema not in MESSAGE_CLASSES:  # pragma: no cover - every sample has one
            raise LogFormatError(f"no schema {schema}")
        key = (topic, schema)
        if key not in self.channels:
            if schema not in self.schemas:
                self.schemas[schema] = self.mcap.register_schema(
                    schema, "protobuf", build_file_descriptor_set(cls).SerializeToString())
            self.channels[key] = self.mcap.register_channel(
                topic, "protobuf", self.schemas[schema], channel_metadata(sample))
        seq = self.sequence.get(topic, 0)
        self.sequence[topic] = seq + 1
        self.mcap.add_message(self.channels[key], log_ns, int(sample.capture_ns), seq, parts)


def import_bag(bag: str | os.PathLike[str], output: str | os.PathLike[str],
               topic_map: TopicMap | None = None) -> ImportReport:
    """Convert ``bag`` (a ROS 1 ``.bag`` file or a ROS 2 bag folder) into ``output``."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    mapping = topic_map or TopicMap.default()
    src, dst = Path(bag), Path(output)
    if not src.exists():
        raise BagImportError(f"bag {src} does not exist")
    report = ImportReport(dst)
    try:
        with AnyReader([src]) as reader, atomic_output(dst) as stream:
            writer = _Writer(stream, {"source": "rosbag import", "bag": src.name,
                                      "robot": "unknown (imported)"})
            wanted = []
            for conn in sorted(reader.connections, key=lambda c: (c.topic, c.msgtype)):
                rule = mapping.rules.get(conn.topic)
                if rule is None:
                    report.skipped[conn.topic] = f"{conn.msgtype}: not in the topic mapping"
                elif conn.msgtype not in CONVERTERS or not any(
                        TOPICS[rule.topic].sample_type is t
                        for t in TARGET_TYPES[conn.msgtype]):
                    report.skipped[conn.topic] = (f"{conn.msgtype}: cannot become "
                                                  f"{rule.topic}")
                else:
                    wanted.append(conn)
            for conn, timestamp, raw in reader.messages(connections=wanted):
                rule = mapping.rules[conn.topic]
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                    sample = CONVERTERS[conn.msgtype](msg, rule, stamp_ns(msg, int(timestamp)))
                except (BagImportError, LogFormatError, ValueError) as err:
                    report.failed.setdefault(conn.topic, str(err))
                    continue
                writer.write(rule.topic, sample, int(timestamp))
                report.written[rule.topic] = report.written.get(rule.topic, 0) + 1
            writer.mcap.finish()
    except AnyReaderError as err:
        raise BagImportError(f"cannot read bag {src}: {err}") from err
    return report
