"""A disk that holds the recorder's writer still: its writes block, once held, until
released, so what the queue takes and drops is decided by a test, never by timing."""

from __future__ import annotations

import io
import threading

__all__ = ["GatedDisk", "GatedFile"]


class GatedDisk(io.BytesIO):
    """An in-memory disk; :meth:`hold` makes the next writes block until :meth:`release`,
    and :attr:`entered` is set when the writer is blocked in one."""

    def __init__(self) -> None:
        super().__init__()
        self.held = False
        self.entered = threading.Event()
        self.gate = threading.Event()

    def hold(self) -> None:
        self.entered.clear()
        self.gate.clear()
        self.held = True

    def release(self) -> None:
        self.held = False
        self.gate.set()

    def wait_if_held(self) -> None:
        if self.held:
            self.entered.set()
            assert self.gate.wait(60), "the test never released the disk"

    def write(self, data) -> int:  # type: ignore[no-untyped-def, override]
        self.wait_if_held()
        return super().write(data)


class GatedFile:
    """A real output file whose writes wait on ``gate`` (a :class:`GatedDisk`)."""

    def __init__(self, f, gate: GatedDisk) -> None:  # type: ignore[no-untyped-def]
        self._f, self._gate = f, gate

    def write(self, data) -> int:  # type: ignore[no-untyped-def]
        self._gate.wait_if_held()
        return int(self._f.write(data))

    def __getattr__(self, name: str):  # type: ignore[no-untyped-def]
        return getattr(self._f, name)
