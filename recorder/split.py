"""Split recordings: the names of their parts, and finding the parts of one recording.

A recording split by size or duration (``RecorderOptions.split_size`` /
``split_duration_s``) is the files ``NAME_000.mcap``, ``NAME_001.mcap``, ... in one
folder. :func:`resolve_inputs` turns what a user names on the command line (files, or a
folder) into the files to read, groups the parts of each split recording and says which
parts are missing (a gap in the numbers, or a part named but absent), so that every
reading command gives the same warning.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from recorder.errors import RecorderError

__all__ = ["RecordingInputs", "SplitGroup", "resolve_inputs", "split_index", "split_path"]

_PART = re.compile(r"^(?P<stem>.+)_(?P<index>\d{3,})$")


def split_path(path: Path, index: int) -> Path:
    """The name of the ``index``-th file of a split recording: ``NAME_003.mcap``."""
    return path.with_name(f"{path.stem}_{index:03d}{path.suffix or '.mcap'}")


def split_index(path: Path) -> tuple[Path, int] | None:
    """``(NAME.mcap, 3)`` for ``NAME_003.mcap``; ``None`` for a name that is not a part."""
    match = _PART.match(path.stem)
    if match is None:
        return None
    return path.with_name(match["stem"] + (path.suffix or ".mcap")), int(match["index"])


@dataclass(frozen=True, slots=True)
class SplitGroup:
    """The parts of one split recording that were found, and the missing ones."""

    base: Path
    parts: tuple[Path, ...]
    missing: tuple[Path, ...]

    @property
    def warning(self) -> str:
        """A one-line warning when parts are missing, else ``""``."""
        if not self.missing:
            return ""
        names = ", ".join(p.name for p in self.missing)
        n = len(self.missing)
        return (f"split recording {self.base.parent / (self.base.stem + '_NNN')}"
                f"{self.base.suffix}: {n} part{'s' if n != 1 else ''} missing ({names}); "
                f"{len(self.parts)} part{'s' if len(self.parts) != 1 else ''} found")


@dataclass(frozen=True, slots=True)
class RecordingInputs:
    """The files to read (folders expanded, in name order) and the split groups among them."""

    files: tuple[Path, ...]
    groups: tuple[SplitGroup, ...]

    @property
    def warnings(self) -> tuple[str, ...]:
        return tuple(g.warning for g in self.groups if g.warning)


def _folder_files(folder: Path) -> list[Path]:
    try:
        names = sorted(os.listdir(folder))
    except OSError as err:
        raise RecorderError(f"cannot list {folder}: {err.strerror}") from err
    files = [folder / n for n in names
             if n.endswith(".mcap") and not n.startswith(".") and (folder / n).is_file()]
    if not files:
        raise RecorderError(f"{folder} holds no .mcap files")
    return files


def resolve_inputs(inputs: Iterable[str | os.PathLike[str]]) -> RecordingInputs:
    """Expand folders, keep files as named, and group the parts of split recordings.

    A part is missing when its number lies below the highest number seen (among the
    inputs and their siblings on disk) and no such file exists, or when it was named
    but does not exist. Named files are kept in ``files`` even when they do not exist
    (the reader names them in its error).
    """
    files: list[Path] = []
    for item in map(Path, inputs):
        files.extend(_folder_files(item) if item.is_dir() else [item])
    by_base: dict[Path, dict[int, Path]] = {}
    for f in files:
        found = split_index(f)
        if found is not None:
            by_base.setdefault(found[0], {})[found[1]] = f
    groups = []
    for base, named in sorted(by_base.items()):
        on_disk = {}
        for sibling in base.parent.glob(f"{_glob_escape(base.stem)}_[0-9][0-9][0-9]*"
                                        f"{base.suffix or '.mcap'}"):
            found = split_index(sibling)
            if found is not None and found[0] == base:
                on_disk[found[1]] = sibling
        top = max([*named, *on_disk], default=-1)
        missing = [split_path(base, i) for i in range(top + 1)
                   if i not in on_disk]
        present = tuple(p for i, p in sorted(named.items()) if i in on_disk)
        groups.append(SplitGroup(base, present, tuple(missing)))
    return RecordingInputs(tuple(files), tuple(groups))


def _glob_escape(text: str) -> str:
    """``text`` with the glob metacharacters escaped."""
    return re.sub(r"([*?\[])", r"[\1]", text)
