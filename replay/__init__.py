"""Replay of recordings through the pipeline (reading, sync, scheduling, sinks, regression).

The main verbs and records, importable from the package itself::

    from replay import open_recording, replay_recording
    run = replay_recording(["recordings/table1.mcap"])        # ground truth -> dialogue -> plan
    print(run.digest, run.summary["plans"][0]["plan"])

    from replay import Player, ReplayConfig, Synchroniser, run_replay
    with open_recording("session.mcap") as rec:
        result = run_replay(rec, ReplayConfig(kb_source="perception"))

The names are loaded on first use, so ``import replay`` stays cheap (``docs/replay.md``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from replay.errors import ReplayError

if TYPE_CHECKING:
    from replay.bagimport import ImportReport, TopicMap, import_bag
    from replay.batch import BatchJob, group_recordings, run_batch, write_table
    from replay.diff import diff_files
    from replay.engine import ReplayConfig, ReplayResult, run_replay
    from replay.golden import check_golden, compare_summaries, golden_cases
    from replay.groundtruth import kb_from_ground_truth
    from replay.kbmsg import kb_from_message, kb_to_message
    from replay.kbsource import KB_SOURCES, SCHEDULES, KBSource, make_kb_source
    from replay.player import Player, Window
    from replay.reader import LogMessage, Recording, open_recording
    from replay.run import ReplayRun, replay_recording
    from replay.sample import sample_recording
    from replay.sinks import SINKS, Sink
    from replay.sync import SyncConfig, SyncedFrame, Synchroniser

__all__ = [
    "KB_SOURCES",
    "SCHEDULES",
    "SINKS",
    "BatchJob",
    "ImportReport",
    "KBSource",
    "LogMessage",
    "Player",
    "Recording",
    "ReplayConfig",
    "ReplayError",
    "ReplayResult",
    "ReplayRun",
    "Sink",
    "SyncConfig",
    "SyncedFrame",
    "Synchroniser",
    "TopicMap",
    "Window",
    "check_golden",
    "compare_summaries",
    "diff_files",
    "golden_cases",
    "group_recordings",
    "import_bag",
    "kb_from_ground_truth",
    "kb_from_message",
    "kb_to_message",
    "make_kb_source",
    "open_recording",
    "replay_recording",
    "run_batch",
    "run_replay",
    "sample_recording",
    "write_table",
]

_HOME = {
    "ImportReport": "bagimport", "TopicMap": "bagimport", "import_bag": "bagimport",
    "BatchJob": "batch", "group_recordings": "batch", "run_batch": "batch",
    "write_table": "batch", "diff_files": "diff",
    "ReplayConfig": "engine", "ReplayResult": "engine", "run_replay": "engine",
    "check_golden": "golden", "compare_summaries": "golden", "golden_cases": "golden",
    "kb_from_ground_truth": "groundtruth", "kb_from_message": "kbmsg",
    "kb_to_message": "kbmsg", "KB_SOURCES": "kbsource", "SCHEDULES": "kbsource",
    "KBSource": "kbsource", "make_kb_source": "kbsource", "Player": "player",
    "Window": "player", "LogMessage": "reader", "Recording": "reader",
    "open_recording": "reader", "ReplayRun": "run", "replay_recording": "run",
    "sample_recording": "sample", "SINKS": "sinks", "Sink": "sinks",
    "SyncConfig": "sync", "SyncedFrame": "sync", "Synchroniser": "sync",
}


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'replay' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"replay.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
