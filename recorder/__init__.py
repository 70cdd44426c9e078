"""Recording: the log format, the MCAP writer and the sources (the simulated KeJia among them).

The main verbs and records, importable from the package itself::

    from recorder import open_source, record
    stats = record(open_source("sim", scene="table1"), "table1.mcap", duration_s=5)

    from recorder import check_file, read_info, recover

The names are loaded on first use, so ``import recorder`` stays cheap for commands that
only need its errors.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from recorder.errors import RecorderError, SourceError

if TYPE_CHECKING:
    from recorder.atomic import atomic_output
    from recorder.cat import CatMessage, cat_messages
    from recorder.check import CheckReport, check_file
    from recorder.damage import Damage, DamagedRecordingError
    from recorder.edit import EditReport, compress_recording, filter_recording, merge_recordings
    from recorder.info import RecordingInfo, read_info
    from recorder.logformat import CodecOptions
    from recorder.mcapfile import Compression
    from recorder.options import FixedLatency, RecorderOptions, RecordingStats, SystemClock
    from recorder.reading import ReadReport, read_messages
    from recorder.recording import Progress, record
    from recorder.recovery import RecoveryReport, recover
    from recorder.reencode import ReencodeOptions
    from recorder.selection import Selection, TimeBound
    from recorder.sizes import SizeEstimate
    from recorder.sources import Source, open_source, register_source, source_names
    from recorder.split import resolve_inputs, split_path
    from recorder.writer import Recorder

__all__ = [
    "CatMessage",
    "CheckReport",
    "CodecOptions",
    "Compression",
    "Damage",
    "DamagedRecordingError",
    "EditReport",
    "FixedLatency",
    "Progress",
    "ReadReport",
    "Recorder",
    "RecorderError",
    "RecorderOptions",
    "RecordingInfo",
    "RecordingStats",
    "RecoveryReport",
    "ReencodeOptions",
    "Selection",
    "SizeEstimate",
    "Source",
    "SourceError",
    "SystemClock",
    "TimeBound",
    "atomic_output",
    "cat_messages",
    "check_file",
    "compress_recording",
    "filter_recording",
    "merge_recordings",
    "open_source",
    "read_info",
    "read_messages",
    "record",
    "recover",
    "register_source",
    "resolve_inputs",
    "source_names",
    "split_path",
]

_LAZY = {
    "CatMessage": "recorder.cat", "cat_messages": "recorder.cat",
    "EditReport": "recorder.edit", "compress_recording": "recorder.edit",
    "filter_recording": "recorder.edit", "merge_recordings": "recorder.edit",
    "ReencodeOptions": "recorder.reencode", "Selection": "recorder.selection",
    "TimeBound": "recorder.selection",
    "atomic_output": "recorder.atomic", "CheckReport": "recorder.check",
    "check_file": "recorder.check", "Damage": "recorder.damage",
    "DamagedRecordingError": "recorder.damage", "RecordingInfo": "recorder.info",
    "read_info": "recorder.info", "CodecOptions": "recorder.logformat",
    "Compression": "recorder.mcapfile", "FixedLatency": "recorder.options",
    "RecorderOptions": "recorder.options", "RecordingStats": "recorder.options",
    "SystemClock": "recorder.options", "ReadReport": "recorder.reading",
    "read_messages": "recorder.reading", "Progress": "recorder.recording",
    "record": "recorder.recording", "RecoveryReport": "recorder.recovery",
    "recover": "recorder.recovery", "SizeEstimate": "recorder.sizes",
    "Source": "recorder.sources", "open_source": "recorder.sources",
    "register_source": "recorder.sources", "source_names": "recorder.sources",
    "resolve_inputs": "recorder.split", "split_path": "recorder.split",
    "Recorder": "recorder.writer",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'recorder' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
