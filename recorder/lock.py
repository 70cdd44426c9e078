"""Output files that one writer at a time can hold: an exclusive ``flock`` before emptying.

:func:`open_locked` is how the recorder opens what it writes. The lock is taken *before*
the file is truncated, so a second writer on a path that is being written fails with
:class:`~recorder.errors.OutputLockedError` and destroys nothing; the lock is released
when the file is closed (or the process dies). ``overwrite=False`` refuses an existing
file atomically (``O_EXCL``).
"""

from __future__ import annotations

import errno
import fcntl
import os
from pathlib import Path
from typing import IO

from recorder.atomic import OutputExistsError
from recorder.errors import OutputLockedError

__all__ = ["open_locked"]


def open_locked(path: Path, *, overwrite: bool) -> IO[bytes]:
    """``path`` opened for writing under an exclusive ``flock``, then emptied.

    The file is locked *before* it is truncated, so a second writer on a path that is
    being written fails with :class:`OutputLockedError` and destroys nothing;
    ``overwrite=False`` refuses an existing file (:class:`OutputExistsError`).
    """
    flags = os.O_WRONLY | os.O_CREAT | (0 if overwrite else os.O_EXCL)
    try:
        fd = os.open(path, flags, 0o666)
    except FileExistsError as err:
        raise OutputExistsError(f"{path} exists (pass --overwrite to replace it)") from err
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        os.close(fd)
        if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise OutputLockedError(
                f"{path} is being written by another recording (it holds the file's lock); "
                "choose another output or stop that recording") from err
        raise
    try:
        os.ftruncate(fd, 0)
    except OSError as err:  # e.g. /dev/full: a device is not truncated
        if err.errno not in (errno.EINVAL, errno.ENOTTY):
            os.close(fd)
            raise
    return os.fdopen(fd, "wb")
