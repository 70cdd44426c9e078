"""What ``kejia.weg/2`` adds to an example: the review of a human annotation.

A description written in the annotation tool carries, beside the ``kejia.weg/1`` fields,
its review ``status`` (:class:`Status`), the ``time`` it was saved (an ISO 8601 text the
client or the request gives; nothing in the pipeline reads a clock) and the parser's
proposal (``proposal_lf``, ``proposal_grounding``) kept beside the annotator's answer.
A record without any of these is a ``kejia.weg/1`` record and is written as one, so that
files of version 1 stay byte for byte what they were.
"""

from __future__ import annotations

import datetime as _dt
import enum
from collections.abc import Mapping
from typing import Any

__all__ = [
    "FORMATS",
    "FORMAT_V1",
    "FORMAT_V2",
    "MAX_TIME_CHARS",
    "STATUSES",
    "V2_FIELDS",
    "Status",
    "check_time",
    "has_v2_fields",
    "parse_status",
]

FORMAT_V1 = "kejia.weg/1"
FORMAT_V2 = "kejia.weg/2"
FORMATS = (FORMAT_V1, FORMAT_V2)
"""The versions a reader accepts, oldest first."""

V2_FIELDS = ("status", "time", "proposal_lf", "proposal_grounding")
"""The fields of version 2 that version 1 lacks, in the order the writer emits them."""

MAX_TIME_CHARS = 40


class Status(enum.StrEnum):
    """Where a description is in its review.

    ``proposed``: the parser's reading, not yet looked at; ``confirmed``: the annotator
    says the logical form and grounding are right (the only status training uses);
    ``rejected``: the sentence is kept but not used (ungrammatical, ambiguous, off-scene).
    A ``kejia.weg/1`` example has no status and counts as confirmed (it is gold).
    """

    PROPOSED = "proposed"
    CONFIRMED = "confirmed"
    REJECTED = "rejected"


STATUSES: tuple[str, ...] = tuple(s.value for s in Status)


def parse_status(value: Any, where: str, error: type[Exception]) -> Status:
    """The :class:`Status` named by ``value``; ``error`` (naming ``where``) otherwise."""
    if isinstance(value, Status):
        return value
    try:
        return Status(value)
    except ValueError as err:
        raise error(f"{where}: field 'status' must be one of {list(STATUSES)}, "
                    f"got {value!r}") from err


def check_time(value: Any, where: str, error: type[Exception]) -> str:
    """``value`` if it is an ISO 8601 date and time with a UTC offset
    (``2026-12-16T09:30:00+00:00`` or ``...Z``), at most :data:`MAX_TIME_CHARS` characters."""
    if not isinstance(value, str) or len(value) > MAX_TIME_CHARS:
        raise error(f"{where}: field 'time' must be an ISO 8601 text of at most "
                    f"{MAX_TIME_CHARS} characters, got {value!r}")
    try:
        stamp = _dt.datetime.fromisoformat(value)
    except ValueError as err:
        raise error(f"{where}: field 'time' is not an ISO 8601 date and time "
                    f"(e.g. 2026-12-16T09:30:00Z), got {value!r}") from err
    if stamp.tzinfo is None:
        raise error(f"{where}: field 'time' needs a UTC offset (Z or +00:00), got {value!r}")
    return value


def has_v2_fields(data: Mapping[str, Any]) -> bool:
    """Whether a JSON record uses any field of version 2."""
    return any(data.get(name) is not None for name in V2_FIELDS)
