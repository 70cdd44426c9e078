"""Names of the replay's registries, importable without loading them (for ``--help``).

:mod:`replay.kbsource` registers exactly these names (a test checks it); the command
line uses them for its choices and defaults without importing numpy or the pipeline.
"""

from __future__ import annotations

__all__ = ["DEFAULT_KB_SOURCE", "DEFAULT_SCHEDULE", "KB_SOURCE_NAMES", "SCHEDULE_NAMES"]

KB_SOURCE_NAMES = ("perception", "ground-truth")
SCHEDULE_NAMES = ("turn", "every", "change")
DEFAULT_KB_SOURCE = "ground-truth"
DEFAULT_SCHEDULE = "turn"
