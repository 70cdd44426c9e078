"""What bounds the planners: a deadline, ground-program size estimates, bounded grounding.

- :class:`Deadline`: the end of a ``plan`` call's time limit, on the monotonic clock (it
  decides only *whether* a planner gives up, never what a plan is; outputs hold no time).
- :func:`ground_units`: an estimate, made in Python before anything is grounded, of the
  ground program that each step of the ASP encoding adds: the grasp or put-down
  candidates of that step (the movable objects whose earliest-grasp window is open, see
  ``theory.lp``) plus one inertia instance per initial relation. Measured on wide and
  random scenes of 50 to 800 objects, clingo's ground atoms plus rules are 2.4 to 2.8
  times this count and the process takes about 270 bytes per ground atom or rule
  (grounding and solving), hence :data:`BYTES_PER_UNIT`.
- :func:`ground_bounded`: grounds the parts of a program in chunks of at most
  :data:`CHUNK_UNITS` estimated units, in a worker thread (clingo releases the GIL while
  it grounds) that the caller waits for only until the deadline. On time-out the caller
  gets its error at once; the worker stops after the chunk it is in (clingo cannot
  interrupt a ground call), so background work past the deadline is bounded by one chunk.
"""

from __future__ import annotations

import bisect
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = [
    "BYTES_PER_UNIT",
    "CHUNK_UNITS",
    "Deadline",
    "chunked",
    "ground_bounded",
    "ground_units",
]

BYTES_PER_UNIT = 800
CHUNK_UNITS = 100_000


@dataclass(frozen=True, slots=True)
class Deadline:
    """``limit_s`` seconds after :meth:`start` (``None``: no limit)."""

    limit_s: float | None
    end: float | None

    @classmethod
    def start(cls, limit_s: float | None) -> Deadline:
        return cls(limit_s, None if limit_s is None else time.monotonic() + limit_s)

    def remaining(self) -> float | None:
        """Seconds left (``0.0`` once passed), or ``None`` without a limit."""
        return None if self.end is None else max(0.0, self.end - time.monotonic())

    def expired(self) -> bool:
        return self.end is not None and time.monotonic() >= self.end


def ground_units(earliest: Iterable[int], relations: int, steps: range,
                 give: bool = False) -> list[int]:
    """The estimated ground size each step of ``steps`` adds (see the module doc).

    ``earliest`` holds each movable object's earliest grasp step; step ``t`` holds the
    action from state ``t - 1`` to ``t``: a grasp when ``t - 1`` is even (the objects with
    ``earliest <= t - 1``), a put-down (or hand-over) when odd (``earliest < t - 1``).
    """
    opens = sorted(earliest)
    out = []
    for t in steps:
        s = t - 1
        candidates = (bisect.bisect_right(opens, s) if s % 2 == 0
                      else bisect.bisect_left(opens, s) + (1 if give else 0))
        out.append(candidates + relations + 1)
    return out


def chunked(items: Sequence[Any], units: Sequence[int], limit: int = CHUNK_UNITS) -> list[
        list[Any]]:
    """``items`` in consecutive chunks of at most ``limit`` units (at least one item each)."""
    chunks: list[list[Any]] = []
    size = limit
    for item, u in zip(items, units, strict=True):
        if size + u > limit or not chunks:
            chunks.append([])
            size = 0
        chunks[-1].append(item)
        size += u
    return chunks


def ground_bounded(ground: Callable[[Any], None], chunks: Sequence[Any], deadline: Deadline,
                   timeout: Callable[[], BaseException]) -> None:
    """Call ``ground(chunk)`` for each chunk, giving up at ``deadline`` with ``timeout()``.

    Without a limit the chunks are grounded here; with one, in a worker thread that the
    caller waits for until the deadline (see the module doc). An error of ``ground`` is
    raised here.
    """
    if deadline.end is None:
        for chunk in chunks:
            ground(chunk)
        return
    cancel = threading.Event()
    failure: list[BaseException] = []

    def work() -> None:
        try:
            for chunk in chunks:
                if cancel.is_set():
                    return
                ground(chunk)
        except BaseException as err:  # handed to the caller
            failure.append(err)

    worker = threading.Thread(target=work, name="kejia-asp-ground")
    worker.start()
    try:
        worker.join(deadline.remaining())
    finally:
        if worker.is_alive():
            cancel.set()
    if worker.is_alive():
        raise timeout()
    if failure:
        raise failure[0]
