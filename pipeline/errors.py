"""The root exception of the pipeline and its direct subclasses."""

from __future__ import annotations

__all__ = ["KBError", "KBFormatError", "PipelineError"]


class PipelineError(Exception):
    """Root of every error raised by :mod:`pipeline`."""


class KBError(PipelineError):
    """A knowledge base is malformed (unknown ids, contradictory relations, bad JSON form)."""


class KBFormatError(KBError):
    """A knowledge-base document does not have the ``kejia.kb/1`` form (JSON Schema level).

    ``path`` names the bad value, e.g. ``objects[3].relations.behind[1]`` (empty: the whole
    document). The other :class:`KBError` cases are semantic (an unknown or duplicate id,
    contradictory relations), beyond what the JSON Schema can say.
    """

    def __init__(self, path: str, message: str) -> None:
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)
