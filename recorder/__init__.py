"""Recording: the log format, the MCAP writer and the sources (the simulated KeJia among them)."""

from recorder.errors import RecorderError, SourceError

__all__ = ["RecorderError", "SourceError"]
