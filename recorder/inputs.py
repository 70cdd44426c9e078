"""The input side of the editing verbs (``cat``, ``filter``, ``merge``, ``compress``).

:func:`open_inputs` opens one or several MCAP files with the ``mcap`` package's indexed
reader (chunk CRCs checked) and describes each (:class:`InputFile`: its header, topics,
message span, metadata and attachments, from :func:`recorder.info.read_info`).
:func:`iter_messages` yields the messages a :class:`~recorder.selection.ResolvedSelection`
takes, from all files merged by log time (ties in file order, then in each file's
order), as :class:`InputMessage` tuples. Errors of the reader (a damaged or truncated
file, a bad CRC) become :class:`InputError` naming the file.
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from mcap.reader import McapReader, make_reader
from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema

from recorder.errors import RecorderError
from recorder.info import RecordingInfo, read_info
from recorder.selection import ResolvedSelection, Selection

__all__ = ["InputError", "InputFile", "InputMessage", "iter_messages", "open_inputs",
           "resolve_selection"]


class InputError(RecorderError):
    """An input file cannot be read (missing, not MCAP, damaged, bad CRC)."""


@dataclass(frozen=True, slots=True)
class InputMessage:
    """A message of input ``index`` with its schema (``None``: schemaless) and channel."""

    index: int
    schema: Schema | None
    channel: Channel
    message: Message


@dataclass(slots=True)
class InputFile:
    """One open input: its path, header, what :func:`read_info` found, and its reader."""

    path: Path
    info: RecordingInfo
    header: Header | None
    _stream: IO[bytes]
    _reader: McapReader

    def metadata(self) -> list[Metadata]:
        with _reading(self.path):
            self._stream.seek(0)
            return list(make_reader(self._stream).iter_metadata())

    def attachments(self) -> list[Attachment]:
        with _reading(self.path):
            self._stream.seek(0)
            return list(make_reader(self._stream).iter_attachments())

    def channels(self) -> list[tuple[Schema | None, Channel]]:
        """The channels the summary lists (empty for a file without a summary)."""
        with _reading(self.path):
            self._stream.seek(0)
            summary = make_reader(self._stream).get_summary()
        if summary is None:
            return []
        return [(summary.schemas.get(c.schema_id), c)
                for _cid, c in sorted(summary.channels.items())]


@contextmanager
def _reading(path: Path) -> Iterator[None]:
    """Translate the reader's exceptions (mcap raises bare ValueError, struct.error,
    EOFError, zstd errors...) into an :class:`InputError` naming ``path``."""
    try:
        yield
    except RecorderError:
        raise
    except OSError as err:
        raise InputError(f"cannot read {path}: {err.strerror or err}") from err
    except Exception as err:
        raise InputError(
            f"{path} is not a readable MCAP file ({type(err).__name__}: {err}); if the "
            f"recording was interrupted, run `kejia recover {path}` first") from err


@contextmanager
def open_inputs(paths: Sequence[str | os.PathLike[str]]) -> Iterator[list[InputFile]]:
    """Open ``paths`` (at least one) for reading; closed when the block ends."""
    if not paths:
        raise InputError("no input file given")
    with ExitStack() as stack:
        inputs = []
        for raw in paths:
            path = Path(raw)
            if path.is_dir():
                raise InputError(f"{path} is a folder, not an MCAP file")
            info = read_info(path)  # names the file when it is missing or not MCAP
            try:
                stream = stack.enter_context(open(path, "rb"))
            except OSError as err:
                raise InputError(f"cannot read {path}: {err.strerror}") from err
            with _reading(path):
                reader = make_reader(stream, validate_crcs=True)
                header = reader.get_header()
            inputs.append(InputFile(path, info, header, stream, reader))
        yield inputs


def resolve_selection(selection: Selection, inputs: Sequence[InputFile]) -> ResolvedSelection:
    """Check ``selection`` against the inputs taken together (topics of any of them; time
    relative to the earliest first message)."""
    topics = {t.topic for f in inputs for t in f.info.topics}
    firsts = [f.info.start_ns for f in inputs if f.info.start_ns is not None]
    lasts = [f.info.end_ns for f in inputs if f.info.end_ns is not None]
    where = str(inputs[0].path) if len(inputs) == 1 else (
        f"the {len(inputs)} inputs ({', '.join(str(f.path) for f in inputs)})")
    return selection.resolve(topics, min(firsts, default=None), max(lasts, default=None),
                             where=where)


def _file_messages(index: int, f: InputFile, sel: ResolvedSelection
                   ) -> Iterator[InputMessage]:
    kwargs: dict[str, Any] = {"log_time_order": True}
    if sel.topics is not None:
        kwargs["topics"] = sorted(sel.topics)
    if sel.start_ns is not None:
        kwargs["starting_at"] = sel.start_ns
    if sel.end_ns is not None:
        kwargs["ending_before"] = sel.end_ns
    with _reading(f.path):
        f._stream.seek(0)
        for schema, channel, message in f._reader.iter_messages(**kwargs):
            if sel.takes(channel.topic) and sel.takes_time(message.log_time):
                yield InputMessage(index, schema, channel, message)


def iter_messages(inputs: Sequence[InputFile], selection: ResolvedSelection
                  ) -> Iterator[InputMessage]:
    """The selected messages of all inputs, merged by log time (ties: input order)."""
    streams = [_file_messages(i, f, selection) for i, f in enumerate(inputs)]
    if len(streams) == 1:
        yield from streams[0]
        return
    yield from heapq.merge(*streams, key=lambda m: (m.message.log_time, m.index))
