"""Editing recordings: filter, merge and re-encode, the verbs of the mcap CLI's kind.

Each verb reads MCAP files (:mod:`recorder.inputs`: indexed reader, chunk CRCs checked),
takes the messages a :class:`~recorder.selection.Selection` selects (topics, a log-time
window), optionally re-encodes images (:mod:`recorder.reencode`), and writes one new,
indexed MCAP file (:mod:`recorder.sink`: the recorder's chunked writer, or the ``mcap``
package's when attachments must be kept; chunks compressed zstd, lz4 or not at all):

- :func:`filter_recording`: the selected messages of one file;
- :func:`merge_recordings`: the messages of several files in log-time order (ties in
  the order the files are given), e.g. the parts of a split recording;
- :func:`compress_recording`: a file with other image codecs and chunk compression.

What is kept: every message's bytes, log time, publish time and sequence (unless it is
re-encoded), the schemas and channels (equal schemas and equal channels of several
inputs become one; channels are kept even when the window holds none of their
messages), every metadata record and every attachment, in input order. The ``recording``
metadata's ``compression`` (and, for re-encoded kinds, ``rgb_codec`` / ``depth_codec``)
keys are updated to what the new file holds, and an ``edit`` metadata record says what
was done (the operation, the inputs' file names, the selection). Outputs are written
through :func:`recorder.atomic.atomic_output`: a failure leaves an existing output as
it was, and an output that is one of the inputs is refused before anything is read.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import IO

from mcap.records import Attachment, Channel, Schema

from recorder.atomic import atomic_output
from recorder.damage import plural
from recorder.errors import RecorderError
from recorder.inputs import InputMessage, Inputs, open_inputs
from recorder.mcapfile import Compression
from recorder.reencode import Outcome, ReencodeOptions, Reencoder, SchemaKey
from recorder.selection import ResolvedSelection, Selection
from recorder.sink import Sink, open_sink

__all__ = [
    "EDIT_METADATA",
    "EditError",
    "EditReport",
    "Progress",
    "compress_recording",
    "filter_recording",
    "merge_recordings",
]

EDIT_METADATA = "edit"
"""Name of the metadata record an edited file gets."""
_RECORDING_METADATA = "recording"  # recorder.writer.RECORDING_METADATA

_Paths = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]

Progress = Callable[[int | None], AbstractContextManager[Callable[[int], None]]]
"""``progress(total)`` opens a display and yields ``tick(n)`` (``kejia.progress.progress``)."""


class EditError(RecorderError):
    """An edit that cannot be done (the output is an input, no inputs, bad options)."""


@dataclass(frozen=True, slots=True)
class EditReport:
    """What an edit wrote."""

    operation: str
    inputs: tuple[Path, ...]
    output: Path
    messages: int
    per_topic: Mapping[str, int]
    metadata: int
    attachments: int
    reencoded: int
    kept_undecodable: int
    warnings: tuple[str, ...] = ()

    def summary(self) -> str:
        n_topics = len(self.per_topic)
        lines = [f"wrote {plural(self.messages, 'message')} on {plural(n_topics, 'topic')}, "
                 f"{plural(self.metadata, 'metadata record')} and "
                 f"{plural(self.attachments, 'attachment')} to {self.output}"]
        if self.operation == "compress":
            lines.append(f"re-encoded {plural(self.reencoded, 'image')}")
        if self.kept_undecodable:
            lines.append(f"copied {plural(self.kept_undecodable, 'image')} as they were "
                         "(their encoding cannot be decoded)")
        return "\n".join(lines)


def filter_recording(path: _Paths, output: str | os.PathLike[str],
                     selection: Selection | None = None, *,
                     compression: Compression = Compression.ZSTD,
                     skip_damaged: bool = False,
                     progress: Progress | None = None) -> EditReport:
    """Write the messages of ``path`` that ``selection`` takes to ``output``. ``path`` is
    one file, or several (a folder, the parts of a split recording) read as one."""
    return _edit("filter", path, output, selection, None, compression, skip_damaged,
                 progress)


def merge_recordings(paths: Sequence[str | os.PathLike[str]], output: str | os.PathLike[str],
                     selection: Selection | None = None, *,
                     compression: Compression = Compression.ZSTD,
                     skip_damaged: bool = False,
                     progress: Progress | None = None) -> EditReport:
    """Write the messages of all ``paths`` (two or more files, or folders of them) in
    log-time order to ``output``."""
    return _edit("merge", list(paths), output, selection, None, compression, skip_damaged,
                 progress)


def compress_recording(path: _Paths, output: str | os.PathLike[str],
                       options: ReencodeOptions | None = None, *,
                       selection: Selection | None = None,
                       compression: Compression = Compression.ZSTD,
                       skip_damaged: bool = False, threads: int | None = None,
                       progress: Progress | None = None) -> EditReport:
    """Write ``path`` (one file, or several read as one) to ``output`` with the image
    codecs of ``options`` and ``compression``. Images are re-encoded on ``threads``
    threads (default: the CPUs, at most 4); the output does not depend on them."""
    return _edit("compress", path, output, selection, options or ReencodeOptions(),
                 compression, skip_damaged, progress, threads)


# ---------------------------------------------------------------------- the copy
def _check_output(inputs: Sequence[Path], output: Path) -> None:
    for p in inputs:
        same = output.resolve() == p.resolve()
        if not same and output.exists() and p.exists():
            same = os.path.samefile(output, p)
        if same:
            raise EditError(f"the output {output} is the input {p}: choose another name "
                            "with -o (inputs are never modified)")


def _library() -> str:
    try:
        from importlib.metadata import version

        return f"kejia {version('kejia')}"
    except Exception:  # not installed (running from a checkout)
        return "kejia (unknown version)"


class _Output:
    """The output writer with schema and channel deduplication."""

    def __init__(self, writer: Sink, reencoder: Reencoder | None) -> None:
        self._writer = writer
        self._reencoder = reencoder
        self._schemas: dict[SchemaKey, int] = {}
        self._channels: dict[tuple[object, ...], int] = {}
        self._by_input: dict[tuple[int, int, SchemaKey | None], int] = {}
        self.per_topic: dict[str, int] = {}
        self.converted = 0
        self.undecodable = 0

    def _schema_id(self, key: SchemaKey | None) -> int:
        if key is None:
            return 0
        sid = self._schemas.get(key)
        if sid is None:
            sid = self._schemas[key] = self._writer.register_schema(*key)
        return sid

    def channel_id(self, index: int, channel: Channel, schema: SchemaKey | None) -> int:
        cid = self._by_input.get((index, channel.id, schema))
        if cid is not None:
            return cid
        sid = self._schema_id(schema)
        key = (channel.topic, channel.message_encoding, sid,
               tuple(sorted(channel.metadata.items())))
        cid = self._channels.get(key)
        if cid is None:
            cid = self._channels[key] = self._writer.register_channel(
                channel.topic, channel.message_encoding, sid, dict(channel.metadata))
        self._by_input[(index, channel.id, schema)] = cid
        return cid

    def has_channel(self, index: int, channel: Channel) -> bool:
        return any(k[0] == index and k[1] == channel.id for k in self._by_input)

    def write(self, messages: Iterable[InputMessage], tick: Callable[[int], None] | None,
              threads: int) -> None:
        """Write ``messages`` in order, re-encoded when a re-encoder is given."""
        if self._reencoder is None:
            for m in messages:
                self._add(m, _key(m.schema), m.message.data)
                if tick is not None:
                    tick(1)
            return
        for m, result in self._reencoder.map(messages, _reencode_args, threads):
            if result.outcome is Outcome.CONVERTED:
                self.converted += 1
            elif result.outcome is Outcome.UNDECODABLE:
                self.undecodable += 1
            self._add(m, result.schema, result.data)
            if tick is not None:
                tick(1)

    def _add(self, m: InputMessage, schema: SchemaKey | None, data: bytes) -> None:
        cid = self.channel_id(m.index, m.channel, schema)
        self._writer.add_message(cid, m.message.log_time, m.message.publish_time,
                                 m.message.sequence, data)
        self.per_topic[m.channel.topic] = self.per_topic.get(m.channel.topic, 0) + 1


def _reencode_args(m: InputMessage) -> tuple[str, SchemaKey, bytes, Mapping[str, str]]:
    schema = _key(m.schema) or ("", "", b"")  # schemaless: never an image
    return m.channel.topic, schema, m.message.data, m.channel.metadata


def _key(schema: Schema | None) -> SchemaKey | None:
    if schema is None or schema.id == 0:
        return None
    return (schema.name, schema.encoding, bytes(schema.data))


def _metadata(name: str, data: Mapping[str, str], compression: Compression,
              reencode: ReencodeOptions | None) -> dict[str, str]:
    out = dict(data)
    if name != _RECORDING_METADATA:
        return out
    if "compression" in out:
        out["compression"] = compression.value
    if reencode is not None:
        for key, codec in (("rgb_codec", reencode.rgb), ("depth_codec", reencode.depth)):
            if codec is not None and key in out:
                out[key] = codec.value
    return out


def _edit_record(job: _Job) -> dict[str, str]:
    sel, selection, reencode = job.resolved, job.selection, job.reencode
    record = {"operation": job.operation,
              "inputs": ", ".join(f.path.name for f in job.inputs.files),
              "compression": job.compression.value}
    if sel.topics is not None:
        record["topics"] = ",".join(sorted(sel.topics))
    if sel.exclude:
        record["exclude"] = ",".join(sorted(sel.exclude))
    if sel.start_ns is not None and selection.start is not None:
        record["start_ns"] = str(sel.start_ns)
        record["start"] = selection.start.text
    if sel.end_ns is not None and selection.end is not None:
        record["end_ns"] = str(sel.end_ns)
        record["end"] = selection.end.text
    if reencode is not None:
        record["rgb_codec"] = reencode.rgb.value if reencode.rgb else "unchanged"
        record["depth_codec"] = reencode.depth.value if reencode.depth else "unchanged"
        record["jpeg_quality"] = str(reencode.jpeg_quality)
        record["png_level"] = str(reencode.png_level)
    return record


@dataclass(frozen=True, slots=True)
class _Job:
    """One edit: what to do, with the inputs open and the selection resolved."""

    operation: str
    target: Path
    inputs: Inputs
    selection: Selection
    resolved: ResolvedSelection
    reencode: ReencodeOptions | None
    compression: Compression
    threads: int

    def total(self) -> int | None:
        """Messages to copy (``None`` when a time window makes it unknown in advance)."""
        if self.resolved.start_ns is not None or self.resolved.end_ns is not None:
            return None
        return sum(t.messages for f in self.inputs.files for t in f.info.topics
                   if self.resolved.takes(t.topic))


def _edit(operation: str, paths: _Paths, output: str | os.PathLike[str],
          selection: Selection | None, reencode: ReencodeOptions | None,
          compression: Compression, skip_damaged: bool, progress: Progress | None,
          threads: int | None = None) -> EditReport:
    named = [paths] if isinstance(paths, str | os.PathLike) else list(paths)
    target = Path(output)
    _check_output([Path(p) for p in named], target)
    reencoder = Reencoder(reencode) if reencode is not None else None
    with open_inputs(named, skip_damaged=skip_damaged) as inputs:
        sources = [f.path for f in inputs.files]
        if operation == "merge" and len(sources) < 2:
            raise EditError(f"merge needs at least two input files, got {len(sources)}")
        _check_output(sources, target)
        selection = selection or Selection()
        job = _Job(operation, target, inputs, selection, inputs.resolve(selection),
                   reencode, Compression(compression),
                   min(4, os.cpu_count() or 1) if threads is None else threads)
        metadata = [(m.name, m.metadata) for m in inputs.metadata()]
        attachments = inputs.attachments()
        try:
            with atomic_output(target) as stream:
                out = _write(job, stream, reencoder, metadata, attachments, progress)
        except OSError as err:  # the output's folder, the disk; inputs raise RecorderError
            raise EditError(f"cannot write {target}: {err.strerror or err}") from err
        warnings = (*inputs.warnings, *inputs.report.lines())
    return EditReport(
        operation=operation, inputs=tuple(sources), output=target,
        messages=sum(out.per_topic.values()), per_topic=MappingProxyType(dict(out.per_topic)),
        metadata=len(metadata) + 1, attachments=len(attachments),
        reencoded=out.converted, kept_undecodable=out.undecodable, warnings=warnings)


def _write(job: _Job, stream: IO[bytes], reencoder: Reencoder | None,
           metadata: Sequence[tuple[str, Mapping[str, str]]],
           attachments: Sequence[Attachment], progress: Progress | None) -> _Output:
    header = job.inputs.files[0].header
    with open_sink(stream, compression=job.compression,
                   profile=header.profile if header else "", library=_library(),
                   attachments=bool(attachments)) as writer:
        out = _Output(writer, reencoder)
        for name, data in metadata:
            writer.add_metadata(name, _metadata(name, data, job.compression, job.reencode))
        for a in attachments:
            writer.add_attachment(a)
        display = progress(job.total()) if progress is not None else nullcontext(None)
        with display as tick:
            out.write(job.inputs.messages(job.resolved), tick, job.threads)
        for index, f in enumerate(job.inputs.files):  # channels with no message in the window
            for schema, channel in f.channels():
                if job.resolved.takes(channel.topic) and not out.has_channel(index, channel):
                    out.channel_id(index, channel, _key(schema))
        writer.add_metadata(EDIT_METADATA, _edit_record(job))
        writer.finish()
    return out
