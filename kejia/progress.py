"""Progress for long work: a bar on a terminal, silence in pipes and files.

``with progress(total, "training") as tick: ... tick(n)`` draws on stderr only when
stderr is a terminal (and ``quiet`` is false), so that piped output and logs stay clean.
It never reads the clock for anything but the display.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import TextIO

__all__ = ["progress"]

_WIDTH = 30


@contextlib.contextmanager
def progress(total: int | None, label: str, *, quiet: bool = False,
             stream: TextIO | None = None) -> Iterator[Callable[[int], None]]:
    """Yield ``tick(n=1)``, which advances the bar by ``n`` items of ``total`` (None: unknown)."""
    out = sys.stderr if stream is None else stream
    shown = not quiet and out.isatty()
    done = 0

    def tick(n: int = 1) -> None:
        nonlocal done
        done += n
        if not shown:
            return
        if total:
            filled = min(_WIDTH, _WIDTH * done // total)
            bar = "#" * filled + "-" * (_WIDTH - filled)
            out.write(f"\r{label} [{bar}] {done}/{total}")
        else:
            out.write(f"\r{label} {done}")
        out.flush()

    try:
        yield tick
    finally:
        if shown:
            out.write("\n")
            out.flush()
