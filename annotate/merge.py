"""Merging several annotators' description files into one dataset.

:func:`merge_descriptions` takes the descriptions of several sources in order and keeps
each id once: a record equal to one already kept is a duplicate (dropped); a different
record with the same id is a conflict, an error naming both sources unless
``on_conflict="latest"``, which keeps the one saved later (``time``; equal times stay an
error). ``confirmed_only`` keeps only the gold ones (confirmed, or of version 1).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from annotate.dataset import Example
from annotate.errors import AnnotateError

__all__ = ["CONFLICT_POLICIES", "MergeError", "MergeResult", "merge_descriptions"]

CONFLICT_POLICIES = ("error", "latest")


class MergeError(AnnotateError):
    """Two sources hold different descriptions under one id."""


@dataclass(frozen=True, slots=True)
class MergeResult:
    """The merged descriptions (first-seen order) and what was dropped."""

    examples: tuple[Example, ...]
    duplicates: int
    replaced: int
    filtered: int


def merge_descriptions(sources: Sequence[tuple[str, Iterable[Example]]], *,
                       on_conflict: str = "error", confirmed_only: bool = False
                       ) -> MergeResult:
    """Merge ``(source name, descriptions)`` pairs (see the module docstring)."""
    if on_conflict not in CONFLICT_POLICIES:
        raise MergeError(f"on_conflict must be one of {list(CONFLICT_POLICIES)}, "
                         f"got {on_conflict!r}")
    kept: dict[str, tuple[str, Example]] = {}
    duplicates = replaced = filtered = 0
    for name, items in sources:
        for ex in items:
            if confirmed_only and not ex.confirmed:
                filtered += 1
                continue
            old = kept.get(ex.id)
            if old is None:
                kept[ex.id] = (name, ex)
            elif old[1] == ex:
                duplicates += 1
            elif on_conflict == "latest" and (ex.time or "") != (old[1].time or ""):
                replaced += 1
                if (ex.time or "") > (old[1].time or ""):
                    kept[ex.id] = (name, ex)
            else:
                raise MergeError(
                    f"description {ex.id!r} differs between {old[0]} and {name}"
                    + ("" if on_conflict == "latest" else
                       " (pass --on-conflict latest to keep the one saved later)")
                    + (" and both were saved at the same time" if on_conflict == "latest"
                       else ""))
    return MergeResult(tuple(e for _, e in kept.values()), duplicates, replaced, filtered)
