"""Replay of recordings through the pipeline (reading, sync, scheduling, sinks, regression)."""

from replay.errors import ReplayError

__all__ = ["ReplayError"]
