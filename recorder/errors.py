"""The root exception of the recorder and its subclasses."""

from __future__ import annotations

__all__ = ["RecorderError", "SourceError"]


class RecorderError(Exception):
    """Root of every error raised by :mod:`recorder`."""


class SourceError(RecorderError):
    """A source (simulator, device, importer) cannot be opened or produced bad data."""
