"""A SCIP 2.0 scanner emulator on TCP: serves laser scans (e.g. the simulator's) the way a
UTM-30LX does, for tests and for trying ``kejia record --robot`` without the robot.

It answers ``SCIP2.0``, ``VV``, ``PP``, ``BM``, ``QT`` and ``MD`` (continuous distance
scans at ``rate_hz`` of the given scans, cycled), time-stamped by a clock of its own
(``offset_s``, ``drift_ppm``: a device clock). Faults on demand: ``garble_every`` (every
n-th scan has a byte changed in a data line), :meth:`kill` (every connection reset and
the port closed, as when the scanner loses power), :meth:`start` again on the same port,
and :meth:`stall` (connections stay open, no more scans).
"""

from __future__ import annotations

import contextlib
import math
import socket
import struct
import threading
import time
from collections.abc import Sequence

import numpy as np

from recorder.live.scip import checksum, encode_number
from recorder.samples import LaserScan

__all__ = ["ScipEmulator"]


def _status(code: bytes) -> bytes:
    return code + checksum(code) + b"\n"


def _data_lines(payload: bytes) -> bytes:
    out = bytearray()
    for i in range(0, len(payload), 64):
        part = payload[i:i + 64]
        out += part + checksum(part) + b"\n"
    return bytes(out)


class ScipEmulator:
    """A scanner on ``127.0.0.1``; :attr:`port` is chosen at the first :meth:`start`."""

    def __init__(self, scans: Sequence[LaserScan], *, rate_hz: float = 40.0,
                 offset_s: float = 1234.5, drift_ppm: float = 100.0, garble_every: int = 0,
                 host: str = "127.0.0.1", port: int = 0) -> None:
        if not scans:
            raise ValueError("the emulator needs at least one scan")
        self.scans = list(scans)
        first = self.scans[0]
        self.ares = round(2 * math.pi / first.angle_increment)
        self.afrt = round(-first.angle_min / first.angle_increment)
        self.nbeams = int(first.ranges.shape[0])
        self.rate_hz, self.offset_s, self.drift_ppm = rate_hz, offset_s, drift_ppm
        self.garble_every = garble_every
        self.host, self.port = host, port
        self.served = 0
        self.garbled = 0
        self._t0 = time.monotonic()
        self._server: socket.socket | None = None
        self._clients: list[socket.socket] = []
        self._lock = threading.Lock()
        self._alive = threading.Event()
        self._stalled_conns: set[socket.socket] = set()
        self.connections = 0

    # ------------------------------------------------------------------ control
    def start(self) -> ScipEmulator:
        server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        server.bind((self.host, self.port))
        server.listen(4)
        self.port = server.getsockname()[1]
        self._server = server
        self._alive.set()
        threading.Thread(target=self._accept, args=(server,), daemon=True,
                         name="scip-emulator").start()
        return self

    def kill(self) -> None:
        """Reset every connection and close the port."""
        self._alive.clear()
        server, self._server = self._server, None
        if server is not None:
            with contextlib.suppress(OSError):
                server.shutdown(socket.SHUT_RDWR)
            server.close()
        with self._lock:
            clients, self._clients = self._clients, []
        for c in clients:
            with contextlib.suppress(OSError):  # RST, not FIN: like a power loss
                c.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            with contextlib.suppress(OSError):
                c.close()

    def stall(self) -> None:
        """Keep the open connections open but send nothing more on them (a new
        connection is served again)."""
        with self._lock:
            self._stalled_conns.update(self._clients)

    def __enter__(self) -> ScipEmulator:
        return self.start() if self._server is None else self

    def __exit__(self, *exc: object) -> None:
        self.kill()

    # ------------------------------------------------------------------ serving
    def _stamp_ms(self) -> int:
        t = time.monotonic() - self._t0
        return int((self.offset_s + t * (1 + self.drift_ppm * 1e-6)) * 1000) & 0xFFFFFF

    def _accept(self, server: socket.socket) -> None:
        while self._alive.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                return
            with self._lock:
                self._clients.append(conn)
                self.connections += 1
            threading.Thread(target=self._serve, args=(conn,), daemon=True,
                             name="scip-emulator-client").start()

    def _serve(self, conn: socket.socket) -> None:
        buf = b""
        streaming: bytes | None = None
        next_t = time.monotonic()
        conn.settimeout(0.005)
        try:
            while self._alive.is_set():
                try:
                    data = conn.recv(4096)
                    if not data:
                        return
                    buf += data
                except TimeoutError:
                    pass
                while b"\n" in buf:
                    line, _, buf = buf.partition(b"\n")
                    reply = self._reply(line.rstrip(b"\r"))
                    if line.startswith(b"MD"):
                        streaming = line.rstrip(b"\r")
                    elif line.startswith(b"QT"):
                        streaming = None
                    conn.sendall(reply)
                if streaming is not None and conn not in self._stalled_conns and \
                        time.monotonic() >= next_t:
                    conn.sendall(self._scan_block(streaming))
                    next_t += 1.0 / self.rate_hz
                    next_t = max(next_t, time.monotonic() - 1.0 / self.rate_hz)
        except OSError:
            return
        finally:
            with contextlib.suppress(OSError):
                conn.close()

    def _reply(self, cmd: bytes) -> bytes:
        echo = cmd + b"\n"
        if cmd == b"SCIP2.0" or cmd in (b"BM", b"QT") or cmd.startswith(b"MD"):
            return echo + _status(b"00") + b"\n"
        if cmd == b"VV":
            body = [b"VEND:Hokuyo Automatic Co.,Ltd. (emulated)", b"PROD:UTM-30LX"]
            return echo + _status(b"00") + b"".join(
                b + b";" + checksum(b) + b"\n" for b in body) + b"\n"
        if cmd == b"PP":
            amax = self.nbeams - 1
            rows = ["MODL:UTM-30LX(emulated)", "DMIN:23", "DMAX:60000", f"ARES:{self.ares}",
                    "AMIN:0", f"AMAX:{amax}", f"AFRT:{self.afrt}",
                    f"SCAN:{round(self.rate_hz * 60)}"]
            return echo + _status(b"00") + b"".join(
                r.encode() + b";" + checksum(r.encode()) + b"\n" for r in rows) + b"\n"
        return echo + _status(b"0E") + b"\n"  # unknown command

    def _scan_block(self, cmd: bytes) -> bytes:
        scan = self.scans[self.served % len(self.scans)]
        self.served += 1
        r = np.asarray(scan.ranges, dtype=np.float64)
        mm = np.where(np.isfinite(r), np.clip(np.rint(r * 1000), 23, 60000), 1).astype(np.int64)
        enc = np.stack([(mm >> 12) & 0x3F, (mm >> 6) & 0x3F, mm & 0x3F], axis=1) + 0x30
        lines = _data_lines(enc.astype(np.uint8).tobytes())
        if self.garble_every and self.served % self.garble_every == 0:
            self.garbled += 1
            lines = lines[:10] + bytes([lines[10] ^ 0x01]) + lines[11:]
        stamp = encode_number(self._stamp_ms(), 4)
        return (cmd + b"\n" + _status(b"99") + stamp + checksum(stamp) + b"\n" + lines
                + b"\n")
