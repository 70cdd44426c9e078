"""Pure computation on in-memory types: perception, language, grounding, dialogue, planning.

Nothing in this package reads or writes logs, talks to rerun or knows about the CLI.
"""

from pipeline.errors import KBError, PipelineError

__all__ = ["KBError", "PipelineError"]
