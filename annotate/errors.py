"""The root exception of the annotation tools."""

from __future__ import annotations

__all__ = ["AnnotateError"]


class AnnotateError(Exception):
    """Root of every error raised by :mod:`annotate`."""
