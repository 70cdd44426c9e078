"""Decoded messages as plain data: ``kejia cat FILE [--json]``.

:func:`cat_messages` yields one :class:`CatMessage` per selected message (topics, a
log-time window; :mod:`recorder.selection`) of one or several files, in log-time order.
Its ``data`` is the message decoded into JSON-ready values: protobuf messages of the
KeJia log format with the compiled classes, other protobuf messages with the schema the
file embeds, JSON messages as they are; anything else is shown by size and digest.
Images are summarised, not dumped: ``{"shape", "dtype", "sha256", "bytes"}``, the digest
taken over the decoded pixels (C order), so the raw and the PNG form of a depth image
have the same digest. Bytes that are not images are ``{"bytes", "sha256"}``.
Timestamps are integers (ns since the Unix epoch), enums their names, and non-finite
floats the strings ``"Infinity"``, ``"-Infinity"`` and ``"NaN"`` (protobuf's JSON
mapping), so every line is valid JSON and the same file gives the same bytes.

:meth:`CatMessage.line` is the one-line text form
``LOG_NS TOPIC [SCHEMA] field=value ...`` (lists of more than 8 values abbreviated);
:meth:`CatMessage.to_json_dict` the form of ``--json`` (one JSON object a line).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message
from mcap.records import Channel, Schema
from mcap_protobuf.decoder import DecoderFactory

from recorder.errors import RecorderError
from recorder.inputs import open_inputs
from recorder.logformat import DECODERS, MESSAGE_CLASSES, decode, parse_message
from recorder.selection import Selection

__all__ = ["CatMessage", "cat_messages", "message_data"]

_LIST_SHOWN = 8
# (schema, bytes field) -> attribute of the decoded sample holding that image
_IMAGE_FIELDS: dict[tuple[str, str], str] = {
    ("foxglove.RawImage", "data"): "data",
    ("foxglove.CompressedImage", "data"): "data",
    ("kejia.SimGroundTruth", "instance_mask_png"): "instance_mask",
}


@dataclass(frozen=True, slots=True)
class CatMessage:
    """One message: where and when it was logged, and its decoded ``data``."""

    topic: str
    schema: str
    log_time: int
    publish_time: int
    sequence: int
    data: Mapping[str, Any]

    def to_json_dict(self) -> dict[str, Any]:
        return {"topic": self.topic, "schema": self.schema, "log_time": self.log_time,
                "publish_time": self.publish_time, "sequence": self.sequence,
                "data": dict(self.data)}

    def line(self) -> str:
        """``LOG_NS TOPIC [SCHEMA] field=value ...`` on one line."""
        fields = " ".join(f"{k}={_text(v)}" for k, v in self.data.items())
        return f"{self.log_time} {self.topic} [{self.schema or 'no schema'}] {fields}".rstrip()


def cat_messages(paths: Sequence[str | os.PathLike[str]],
                 selection: Selection | None = None, *, skip_damaged: bool = False,
                 warn: Callable[[str], None] | None = None) -> Iterator[CatMessage]:
    """The selected messages of ``paths`` (files or folders, merged by log time), decoded.
    ``warn`` receives the warnings: missing parts of a split recording (before the first
    message), damage read around with ``skip_damaged`` (at the end)."""
    with open_inputs(paths, skip_damaged=skip_damaged) as inputs:
        for warning in inputs.warnings:
            if warn is not None:
                warn(warning)
        sel = inputs.resolve(selection or Selection())
        factories = [DecoderFactory() for _ in inputs.files]  # they cache by schema id
        for m in inputs.messages(sel):
            schema_name = m.schema.name if m.schema is not None else ""
            data = message_data(m.schema, m.channel, m.message.data, factories[m.index])
            yield CatMessage(m.channel.topic, schema_name, m.message.log_time,
                             m.message.publish_time, m.message.sequence, data)
        for line in inputs.report.lines():
            if warn is not None:
                warn(line)


def message_data(schema: Schema | None, channel: Channel, data: bytes,
                 protobuf: DecoderFactory | None = None) -> dict[str, Any]:
    """The decoded, JSON-ready content of one message (see the module's docstring);
    ``protobuf`` decodes schemas the log format does not know (one per file: it caches
    message classes by schema id)."""
    decoder = _BY_ENCODING.get(channel.message_encoding, _undecoded)
    return decoder(schema, channel, data, protobuf or DecoderFactory())


# ---------------------------------------------------------------------- decoders
def _protobuf(schema: Schema | None, channel: Channel, data: bytes,
              factory: DecoderFactory) -> dict[str, Any]:
    name = schema.name if schema is not None else ""
    if name in MESSAGE_CLASSES:
        try:
            msg = parse_message(name, data)
        except RecorderError as err:
            return {**_digest(data), "error": str(err)}
        return _message_dict(msg, _images(name, msg, channel.metadata))
    try:
        decode_fn = factory.decoder_for(channel.message_encoding, schema)
        if decode_fn is None:
            return _undecoded(schema, channel, data, factory)
        return _message_dict(decode_fn(data), {})
    except Exception as err:  # a schema or message that protobuf refuses
        return {**_digest(data), "error": f"cannot decode: {err}"}


def _json(schema: Schema | None, channel: Channel, data: bytes,
          factory: DecoderFactory) -> dict[str, Any]:
    try:
        value = json.loads(data)
    except ValueError as err:
        return {**_digest(data), "error": f"not JSON: {err}"}
    return value if isinstance(value, dict) else {"value": value}


def _undecoded(schema: Schema | None, channel: Channel, data: bytes,
               factory: DecoderFactory) -> dict[str, Any]:
    return {"encoding": channel.message_encoding, **_digest(data)}


_Decoder = Callable[[Schema | None, Channel, bytes, DecoderFactory], dict[str, Any]]
_BY_ENCODING: dict[str, _Decoder] = {"protobuf": _protobuf, "json": _json}
"""Decoder of each MCAP message encoding; others are shown by size and digest."""


# ---------------------------------------------------------------------- values
def _digest(data: bytes) -> dict[str, Any]:
    return {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def _images(schema: str, msg: Message, channel_metadata: Mapping[str, str]
            ) -> dict[str, dict[str, Any]]:
    """Summaries of the image fields of ``msg``, by field name."""
    fields = {f: attr for (s, f), attr in _IMAGE_FIELDS.items() if s == schema}
    if not fields or schema not in DECODERS:
        return {}
    try:
        sample = decode(msg, channel_metadata)
    except RecorderError as err:
        return {f: {**_digest(getattr(msg, f)), "error": str(err)} for f in fields}
    out = {}
    for field_name, attr in fields.items():
        array = np.ascontiguousarray(getattr(sample, attr))
        out[field_name] = {"shape": list(array.shape), "dtype": str(array.dtype),
                           "sha256": hashlib.sha256(array.tobytes()).hexdigest(),
                           "bytes": len(getattr(msg, field_name))}
    return out


def _message_dict(msg: Any, images: Mapping[str, dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for field in msg.DESCRIPTOR.fields:
        if field.name in images:
            out[field.name] = images[field.name]
            continue
        value = getattr(msg, field.name)
        if field.is_repeated:
            if field.type == FieldDescriptor.TYPE_MESSAGE and \
                    field.message_type.GetOptions().map_entry:
                vfield = field.message_type.fields_by_name["value"]
                out[field.name] = {str(k): _scalar(vfield, v) for k, v in sorted(value.items())}
            else:
                out[field.name] = [_scalar(field, v) for v in value]
        elif field.has_presence and not msg.HasField(field.name):
            continue  # unset: an absent message or optional field (e.g. supported_by)
        else:
            out[field.name] = _scalar(field, value)
    return out


def _scalar(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        if field.message_type.full_name == "google.protobuf.Timestamp":
            return int(value.seconds) * 1_000_000_000 + int(value.nanos)
        return _message_dict(value, {})
    if field.type == FieldDescriptor.TYPE_BYTES:
        return _digest(value)
    if field.type == FieldDescriptor.TYPE_ENUM:
        enum_value = field.enum_type.values_by_number.get(value)
        return enum_value.name if enum_value is not None else value
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
    return value


def _text(value: Any) -> str:
    if isinstance(value, dict):
        if "sha256" in value:  # an image or a bytes summary
            head = ("x".join(str(n) for n in value["shape"]) + f" {value['dtype']}"
                    if "shape" in value else f"{value['bytes']} bytes")
            return f"<{head} sha256:{value['sha256'][:12]}>"
        return "{" + " ".join(f"{k}={_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        shown = [_text(v) for v in value[:_LIST_SHOWN]]
        if len(value) > _LIST_SHOWN:
            shown.append(f"... {len(value)} values")
        return "[" + ", ".join(shown) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, str):
        return value if value in ("NaN", "Infinity", "-Infinity") else json.dumps(
            value, ensure_ascii=False)
    return str(value)
