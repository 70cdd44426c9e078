"""The Protocol of a live device: what :mod:`recorder.live.session` records from.

A :class:`Device` names itself, lists the topics it produces with their expected rates,
and opens a :class:`Connection`; a connection returns :class:`Reading` batches until it
fails (:class:`DeviceError` or :class:`OSError`: the session reports a gap, closes it and
reconnects with back-off). A reading's sample carries the **device stamp** as its
``capture_ns``; the session stamps the arrival (unless the connection knows it better)
and rewrites the capture time on the recording clock (:mod:`recorder.live.clocks`).

A device that is also a :class:`~recorder.sources.Source` (``samples(duration_s)``) can
be recorded alone by ``kejia record --source NAME``; :func:`device_samples` gives every
device that form.
"""

from __future__ import annotations

import time
import typing
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from recorder.errors import SourceError
from recorder.samples import Sample

__all__ = ["Connection", "Device", "DeviceError", "Reading", "Rejected", "device_samples",
           "device_stall_s", "makes_device"]


class DeviceError(SourceError):
    """A device that cannot be reached, or whose connection failed or sent garbage."""


@dataclass(frozen=True, slots=True)
class Reading:
    """One sample from a device: ``sample.capture_ns`` is the device stamp;
    ``arrival_ns`` the arrival on the recording clock when the connection knows it
    (``None``: the session takes the time it got the reading). ``stamped=False`` says
    the sample had no device stamp (a ROS message without a header, a dialogue line
    without ``stamp``): its capture time is its arrival, and it does not feed the
    device's clock estimate."""

    topic: str
    sample: Sample
    arrival_ns: int | None = None
    stamped: bool = True


@dataclass(frozen=True, slots=True)
class Rejected:
    """Something a device sent for ``topic`` that could not become a sample, and why
    (the session counts it and reports the first of each topic)."""

    topic: str
    reason: str


class Connection(Protocol):
    """An open connection to a device."""

    def read(self, timeout_s: float) -> Sequence[Reading | Rejected]:
        """The readings that arrived, waiting up to ``timeout_s`` for the first (an empty
        sequence when none came). Raises :class:`DeviceError` or :class:`OSError` when the
        connection is lost."""
        ...

    def close(self) -> None: ...


@runtime_checkable
class Device(Protocol):
    """A live device (see the module)."""

    @property
    def name(self) -> str: ...

    @property
    def expected(self) -> Mapping[str, float | None]:
        """Topic -> expected rate in Hz (``None``: irregular, e.g. dialogue turns)."""
        ...

    @property
    def metadata(self) -> Mapping[str, str]: ...

    def connect(self) -> Connection: ...


def makes_device(factory: Any) -> bool:
    """Whether the source factory ``factory`` returns a live device (by its return
    annotation), without calling it: a plain source such as the simulator is only
    opened when a recording starts."""
    try:
        returned = typing.get_type_hints(factory).get("return")
    except Exception:  # an annotation that does not resolve: not a device's
        return False
    return isinstance(returned, type) and callable(getattr(returned, "connect", None))


def device_stall_s(device: Device, default: float) -> float | None:
    """How long ``device`` may send nothing before it is reconnected: its ``stall_s``
    attribute when it has one (``None``: never, e.g. dialogue), else ``default``."""
    return getattr(device, "stall_s", default)


def device_samples(device: Device, duration_s: float, *, timeout_s: float = 0.1
                   ) -> Iterator[tuple[str, Sample]]:
    """``device`` as a plain source: its samples for ``duration_s`` of wall time, with the
    device stamps as capture times, in the order they arrive (no reconnection, no clock
    synchronisation: ``kejia record --robot`` does both)."""
    end = time.monotonic() + duration_s
    conn = device.connect()
    last: dict[str, int] = {}
    try:
        while time.monotonic() < end:
            for r in conn.read(min(timeout_s, max(0.0, end - time.monotonic()))):
                if isinstance(r, Rejected):
                    continue
                ns = int(r.sample.capture_ns)
                if ns >= last.get(r.topic, ns):  # the recorder refuses going backwards
                    last[r.topic] = ns
                    yield r.topic, r.sample
    finally:
        conn.close()
