"""The root exception of the replay."""

from __future__ import annotations

__all__ = ["ReplayError"]


class ReplayError(Exception):
    """Root of every error raised by :mod:`replay`."""
