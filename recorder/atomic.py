"""Outputs that a failure never destroys: write beside the target, rename on success.

:func:`atomic_output` is how every command that writes or rewrites a file (``recover``,
``filter``, ``merge``, ``compress``, derived outputs) opens its output. The bytes go to a
temporary file in the target's folder (same file system, so the final ``os.replace`` is
atomic); on success it is flushed, fsynced and renamed over the target; on any exception
it is removed and the target is left exactly as it was (or absent).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from recorder.errors import RecorderError

__all__ = ["OutputExistsError", "atomic_output"]


class OutputExistsError(RecorderError):
    """The output file exists and overwriting it was not asked for."""


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str], *, overwrite: bool = True,
                  make_parents: bool = True) -> Iterator[IO[bytes]]:
    """A binary stream whose bytes become ``path`` only if the ``with`` block succeeds.

    ``overwrite=False`` refuses an existing ``path`` before anything is written;
    ``make_parents`` creates missing parent folders.
    """
    target = Path(path)
    if not overwrite and target.exists():
        raise OutputExistsError(f"{target} exists (pass --overwrite to replace it)")
    if target.is_dir():
        raise RecorderError(f"{target} is a directory, not an output file")
    if make_parents:
        target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp",
                                    dir=target.parent)
    tmp = Path(tmp_name)
    try:
        os.fchmod(fd, _mode(target))  # mkstemp makes 0600: give what open() would give
        with os.fdopen(fd, "wb") as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        if not overwrite and target.exists():
            raise OutputExistsError(f"{target} appeared while it was being written")
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _mode(target: Path) -> int:
    """The permissions of the replaced file, or those of a new file (0666 less the umask)."""
    with contextlib.suppress(OSError):
        return target.stat().st_mode & 0o7777
    umask = 0o022
    with contextlib.suppress(OSError, ValueError), open("/proc/self/status") as status:
        for line in status:
            if line.startswith("Umask:"):
                umask = int(line.split()[1], 8)
    return 0o666 & ~umask
