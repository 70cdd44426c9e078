"""Any registered :class:`~recorder.sources.Source` (the simulator among them) as a live
device, played at its capture-time pace, so that a robot configuration can mix it with
real devices: the simulator stays a source like any other."""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from recorder.live.device import DeviceError, Reading, Rejected
from recorder.samples import Sample
from recorder.topics import TOPICS

__all__ = ["SourceConnection", "SourceDevice"]

_ENDLESS_S = 365 * 24 * 3600.0


class SourceConnection:
    """The source's samples, each released when its capture time has come."""

    def __init__(self, samples: Iterator[tuple[str, Sample]], topics: frozenset[str]) -> None:
        self._it = (item for item in samples if item[0] in topics)
        self._source_it = samples
        self._next: tuple[str, Sample] | None = None
        self._first: int | None = None
        self._wall0 = 0.0

    def read(self, timeout_s: float) -> Sequence[Reading | Rejected]:
        if self._next is None:
            try:
                self._next = next(self._it)
            except StopIteration as err:
                raise DeviceError("the source has no more samples") from err
        topic, sample = self._next
        if self._first is None:
            self._first, self._wall0 = int(sample.capture_ns), time.monotonic()
        due = self._wall0 + (int(sample.capture_ns) - self._first) / 1e9
        wait = due - time.monotonic()
        if wait > timeout_s:
            time.sleep(timeout_s)
            return ()
        if wait > 0:
            time.sleep(wait)
        self._next = None
        return (Reading(topic, sample),)

    def close(self) -> None:
        close = getattr(self._source_it, "close", None)
        if close is not None:
            close()


@dataclass(frozen=True, slots=True)
class SourceDevice:
    """The registered source ``source`` opened with ``options``; ``topics`` are the
    topics recorded from it (its others are passed over; the expected rate of each from
    ``rates``, else the topic table's)."""

    name: str
    source: str
    topics: tuple[str, ...]
    options: Mapping[str, Any] = field(default_factory=dict)
    rates: Mapping[str, float] = field(default_factory=dict)

    @property
    def expected(self) -> Mapping[str, float | None]:
        return {t: self.rates.get(t, TOPICS[t].rate_hz if t in TOPICS else None)
                for t in self.topics}

    @property
    def metadata(self) -> Mapping[str, str]:
        opts = ", ".join(f"{k}={v}" for k, v in sorted(self.options.items()))
        return {f"device.{self.name}": f"source {self.source} {opts}".strip()}

    def connect(self) -> SourceConnection:
        from recorder.sources import open_source

        src: Any = open_source(self.source, **dict(self.options))
        return SourceConnection(iter(src.samples(_ENDLESS_S)), frozenset(self.topics))
