"""Helpers of the live-source tests: scans from the simulated sample recording, a
speech-side server, and waiting on events (never on wall-time thresholds)."""

from __future__ import annotations

import contextlib
import functools
import socket
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from recorder.live.events import LiveEvent
from recorder.samples import LaserScan

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "table1.mcap"
TIMEOUT_S = 20.0  # generous: a loaded machine is slow, never wrong


@functools.cache
def sim_messages(topic: str) -> tuple[Any, ...]:
    """The samples of ``topic`` in the simulated sample recording."""
    from replay.reader import open_recording

    with open_recording(SAMPLE) as rec:
        return tuple(m.sample for m in rec.messages([topic]))


def sim_scans() -> list[LaserScan]:
    return list(sim_messages("/laser/scan"))


class Events:
    """Collects live events and status snapshots; wait for a condition on them."""

    def __init__(self) -> None:
        self.items: list[LiveEvent] = []
        self.status: Any = None
        self._cond = threading.Condition()

    def __call__(self, ev: LiveEvent) -> None:
        with self._cond:
            self.items.append(ev)
            self._cond.notify_all()

    def on_status(self, st: Any) -> None:
        with self._cond:
            self.status = st
            self._cond.notify_all()

    def wait(self, pred: Callable[[Events], bool], what: str) -> None:
        with self._cond:
            if not self._cond.wait_for(lambda: pred(self), TIMEOUT_S):
                raise AssertionError(f"timed out waiting for {what}; events: "
                                     f"{[e.line() for e in self.items]}")

    def received(self, topic: str) -> int:
        st = self.status
        if st is None:
            return 0
        return next((t.received for t in st.topics if t.topic == topic), 0)

    def has(self, kind: str, topic: str = "", source: str = "") -> int:
        return sum(1 for e in self.items if e.kind == kind and (not topic or e.topic == topic)
                   and (not source or e.source == source))


@contextlib.contextmanager
def speech_server(lines: list[bytes]) -> Iterator[int]:
    """A speech side on 127.0.0.1: sends ``lines`` to each connection, then keeps it open."""
    server = socket.socket()
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", 0))
    server.listen(2)
    stop = threading.Event()
    conns: list[socket.socket] = []

    def serve() -> None:
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                return
            conns.append(conn)
            conn.sendall(b"".join(lines))

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield server.getsockname()[1]
    finally:
        stop.set()
        server.close()
        for c in conns:
            c.close()
