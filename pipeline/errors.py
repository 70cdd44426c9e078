"""The root exception of the pipeline and its direct subclasses."""

from __future__ import annotations

__all__ = ["KBError", "PipelineError"]


class PipelineError(Exception):
    """Root of every error raised by :mod:`pipeline`."""


class KBError(PipelineError):
    """A knowledge base is malformed (unknown ids, contradictory relations, bad JSON form)."""
