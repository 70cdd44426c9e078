"""The root exception of the recorder and its subclasses."""

from __future__ import annotations

__all__ = [
    "BadSampleError",
    "ClockError",
    "DiskFullError",
    "OutputError",
    "OutputLockedError",
    "RecorderClosedError",
    "RecorderError",
    "SourceError",
]


class RecorderError(Exception):
    """Root of every error raised by :mod:`recorder`."""


class SourceError(RecorderError):
    """A source (simulator, device, importer) cannot be opened or produced bad data."""


class BadSampleError(RecorderError):
    """A sample that does not fit its topic (type, image shape or dtype)."""


class ClockError(RecorderError):
    """Capture times that go backwards on a topic."""


class OutputError(RecorderError):
    """The output file cannot be created or written."""


class OutputLockedError(OutputError):
    """Another process holds the lock of the output file (it is writing it)."""


class DiskFullError(OutputError):
    """The disk is full (ENOSPC); what was written before stays recoverable."""


class RecorderClosedError(RecorderError):
    """A write to a recorder that is closed or not started."""
