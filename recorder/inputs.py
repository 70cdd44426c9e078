"""The input side of the editing verbs (``cat``, ``filter``, ``merge``, ``compress``).

:func:`open_inputs` takes what a user names (files, or folders of them: the parts of a
split recording, :func:`recorder.split.resolve_inputs`, whose warnings about missing
parts it keeps) and opens each file for the recorder's checked reader
(:mod:`recorder.reading`: every chunk's CRC checked, files without a summary read by a
sequential scan). :meth:`Inputs.messages` yields the messages a
:class:`~recorder.selection.ResolvedSelection` takes, from all files merged by log time
(ties in the order the files are given, then in each file's order), as
:class:`InputMessage` tuples. Damage is an error naming the file and the byte offset,
unless ``skip_damaged``: then it is read around and listed in :attr:`Inputs.report`.
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema

from recorder.errors import RecorderError
from recorder.indexed import Summary, read_summary
from recorder.info import RecordingInfo, read_info
from recorder.reading import ReadReport, read_file_metadata, read_messages
from recorder.scan import ScanState, file_buffer, scan
from recorder.selection import ResolvedSelection, Selection
from recorder.split import resolve_inputs

__all__ = ["InputError", "InputFile", "InputMessage", "Inputs", "open_inputs"]


class InputError(RecorderError):
    """An input file cannot be read (missing, a folder without recordings, not MCAP)."""


@dataclass(frozen=True, slots=True)
class InputMessage:
    """A message of input ``index`` with its schema (``None``: schemaless) and channel."""

    index: int
    schema: Schema | None
    channel: Channel
    message: Message


@dataclass(frozen=True, slots=True)
class InputFile:
    """One open input: its path, what :func:`read_info` found, its header and summary."""

    path: Path
    info: RecordingInfo
    header: Header | None
    summary: Summary | None
    buf: Any  # the file's bytes (a read-only memory map)

    def channels(self) -> list[tuple[Schema | None, Channel]]:
        """The channels the summary lists (none for a file without a summary)."""
        if self.summary is None:
            return []
        return [(self.summary.schemas.get(c.schema_id), c)
                for _cid, c in sorted(self.summary.channels.items())]


@dataclass(frozen=True, slots=True)
class Inputs:
    """The open inputs, the warnings about split recordings, and what reading skipped."""

    files: tuple[InputFile, ...]
    warnings: tuple[str, ...]
    skip_damaged: bool
    report: ReadReport

    def describe(self) -> str:
        if len(self.files) == 1:
            return str(self.files[0].path)
        return f"the {len(self.files)} inputs ({', '.join(str(f.path) for f in self.files)})"

    def resolve(self, selection: Selection) -> ResolvedSelection:
        """Check ``selection`` against the inputs taken together (the topics of any of
        them; times relative to the earliest first message)."""
        topics = {t.topic for f in self.files for t in f.info.topics}
        firsts = [f.info.start_ns for f in self.files if f.info.start_ns is not None]
        lasts = [f.info.end_ns for f in self.files if f.info.end_ns is not None]
        return selection.resolve(topics, min(firsts, default=None), max(lasts, default=None),
                                 where=self.describe())

    def metadata(self) -> list[Metadata]:
        """Every metadata record, file after file."""
        return [m for f in self.files for m in read_file_metadata(
            f.buf, f.path, skip_damaged=self.skip_damaged, report=self.report)]

    def attachments(self) -> list[Attachment]:
        """Every attachment, file after file (a scan of the top-level records, unless the
        summary's statistics say there are none)."""
        out: list[Attachment] = []
        for f in self.files:
            stats = f.summary.statistics if f.summary is not None else None
            if stats is not None and stats.attachment_count == 0:
                continue  # the summary says there are none: no need to read the file
            state = ScanState()
            out.extend(r for r in scan(f.buf, state, salvage=False, expand_chunks=False)
                       if isinstance(r, Attachment))
        return out

    def messages(self, selection: ResolvedSelection) -> Iterator[InputMessage]:
        """The selected messages of all inputs, merged by log time (ties: input order)."""
        streams = [self._file_messages(i, f, selection) for i, f in enumerate(self.files)]
        if len(streams) == 1:
            yield from streams[0]
            return
        yield from heapq.merge(*streams, key=lambda m: (m.message.log_time, m.index))

    def _file_messages(self, index: int, f: InputFile, sel: ResolvedSelection
                       ) -> Iterator[InputMessage]:
        for schema, channel, message in read_messages(
                f.buf, f.path, topics=sel.topics, skip_damaged=self.skip_damaged,
                report=self.report):
            if sel.takes(channel.topic) and sel.takes_time(message.log_time):
                yield InputMessage(index, schema, channel, message)


def _open(path: Path, stack: ExitStack) -> InputFile:
    if path.is_dir():
        raise InputError(f"{path} is a folder, not an MCAP file")
    info = read_info(path)  # names the file when it is missing or not MCAP
    try:
        stream = stack.enter_context(open(path, "rb"))  # noqa: SIM115
    except OSError as err:
        raise InputError(f"cannot read {path}: {err.strerror}") from err
    buf = file_buffer(stream)
    summary, _problem = read_summary(buf)  # a damaged summary: the reader scans instead
    header = summary.header if summary is not None else None
    if header is None:
        first = next(scan(buf, ScanState(), salvage=False, expand_chunks=False), None)
        header = first if isinstance(first, Header) else None
    return InputFile(path, info, header, summary, buf)


@contextmanager
def open_inputs(paths: Sequence[str | os.PathLike[str]], *, skip_damaged: bool = False
                ) -> Iterator[Inputs]:
    """Open ``paths`` (files, or folders of ``.mcap`` files) for reading."""
    if not paths:
        raise InputError("no input file given")
    resolved = resolve_inputs(paths)
    with ExitStack() as stack:
        files = tuple(_open(p, stack) for p in resolved.files)
        yield Inputs(files, resolved.warnings, skip_damaged, ReadReport())
