"""Fixtures of the recorder tests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import pytest
from mcap.reader import make_reader

from recorder import topics as T
from recorder.logformat import decode, parse_message


def read_messages(path: Path | IO[bytes]) -> list[tuple[str, str, Any]]:
    """(topic, schema, decoded message) of every message of an MCAP file, in file order."""
    stream = open(path, "rb") if isinstance(path, Path) else path  # noqa: SIM115
    try:
        reader = make_reader(stream)
        return [(channel.topic, schema.name, parse_message(schema.name, message.data))
                for schema, channel, message in reader.iter_messages(log_time_order=False)]
    finally:
        if isinstance(path, Path):
            stream.close()


def iter_raw(path: Path) -> Iterator[tuple[Any, Any, Any]]:
    with open(path, "rb") as f:
        yield from make_reader(f).iter_messages(log_time_order=False)


def decode_all(path: Path) -> list[tuple[str, Any]]:
    """(topic, sample) of every message that stands for a sample (mirrors left out)."""
    out = []
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            if T.TOPICS[channel.topic].mirror_of is not None:
                continue
            msg = parse_message(schema.name, message.data)
            out.append((channel.topic, decode(msg, channel.metadata)))
    return out


@pytest.fixture
def tmp_mcap(tmp_path: Path) -> Path:
    return tmp_path / "rec.mcap"
