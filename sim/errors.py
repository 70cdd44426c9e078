"""The root exception of the simulated KeJia and its subclasses."""

from __future__ import annotations

__all__ = ["ExecutionError", "SceneError", "SimError"]


class SimError(Exception):
    """Root of every error raised by :mod:`sim`."""


class SceneError(SimError):
    """A scene spec is malformed or physically inconsistent; the message names the field."""


class ExecutionError(SimError):
    """A plan step cannot be executed in the simulated scene."""
