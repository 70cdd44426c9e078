"""A Hokuyo laser scanner over SCIP 2.0 on TCP (the UTM-30LX's protocol): a small client.

SCIP 2.0 in brief (Hokuyo's "SCIP 2.0 communication protocol specification"): a command
is a line; the reply echoes it, then a status line (two characters and a checksum), then
data lines, and ends with an empty line. Every data line ends with its checksum: the sum
of its bytes, low 6 bits, plus 0x30. Numbers are in 6-bit characters (``c - 0x30``):
distances in 3 characters (millimetres), the time stamp in 4 (milliseconds, wrapping at
2^24). The client sends ``SCIP2.0`` (switch to SCIP 2.0), ``PP`` (the parameters:
``DMIN``, ``DMAX``, ``ARES``, ``AMIN``, ``AMAX``, ``AFRT``, ``SCAN``) and
``MDssssEEEEcc0nn`` (continuous distance scans of steps ``AMIN`` to ``AMAX``), then
reads one block per scan (status ``99``).

A block whose checksum or length is wrong is skipped and counted (:attr:`garbled`); more
than ``max_garbled`` garbled blocks in a row, a closed connection or a read error end
the connection with :class:`~recorder.live.device.DeviceError` (the live session
reconnects). Step ``i`` is at ``(i - AFRT) * 2 pi / ARES`` radians, counter-clockwise
seen from above (the ``laser`` frame); readings under ``DMIN`` (error codes) or over
``DMAX`` become ``inf``. The device stamp of a scan is the scanner's time stamp,
unwrapped, in nanoseconds of the scanner's clock.
"""

from __future__ import annotations

import math
import socket
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from recorder.live.device import DeviceError, Reading
from recorder.samples import LaserScan
from recorder.topics import LASER_FRAME, LASER_SCAN

__all__ = [
    "DEFAULT_PORT",
    "ScipConnection",
    "ScipDevice",
    "ScipParameters",
    "checksum",
    "decode_number",
    "encode_number",
    "open_scip_source",
]

DEFAULT_PORT = 10940
"""The UTM-30LX's TCP port."""


def checksum(data: bytes) -> bytes:
    """The SCIP checksum character of ``data``."""
    return bytes([(sum(data) & 0x3F) + 0x30])


def encode_number(value: int, width: int) -> bytes:
    """``value`` in ``width`` 6-bit characters."""
    out = bytearray()
    for shift in range(width - 1, -1, -1):
        out.append(((value >> (6 * shift)) & 0x3F) + 0x30)
    return bytes(out)


def decode_number(chars: bytes) -> int:
    value = 0
    for c in chars:
        if not 0x30 <= c < 0x70:
            raise ValueError(f"not a SCIP character: {c!r}")
        value = (value << 6) | (c - 0x30)
    return value


@dataclass(frozen=True, slots=True)
class ScipParameters:
    """The scanner's ``PP`` parameters (steps, millimetres, rpm)."""

    model: str
    dmin_mm: int
    dmax_mm: int
    ares: int
    amin: int
    amax: int
    afrt: int
    scan_rpm: int

    @property
    def rate_hz(self) -> float:
        return self.scan_rpm / 60.0

    @classmethod
    def parse(cls, lines: Sequence[bytes]) -> ScipParameters:
        values: dict[str, str] = {}
        for line in lines:
            body = line[:-1]
            if checksum(body[:-1] if body.endswith(b";") else body) != line[-1:] and \
                    checksum(body) != line[-1:]:
                raise DeviceError(f"SCIP PP: bad checksum in {line!r}")
            key, _, value = body.decode("ascii", "replace").partition(":")
            values[key] = value.rstrip(";")
        try:
            return cls(values.get("MODL", "?"), int(values["DMIN"]), int(values["DMAX"]),
                       int(values["ARES"]), int(values["AMIN"]), int(values["AMAX"]),
                       int(values["AFRT"]), int(values["SCAN"]))
        except (KeyError, ValueError) as err:
            raise DeviceError(f"SCIP PP: missing or bad parameter {err}") from err


class _Lines:
    """Lines of a socket, split on LF (CR LF accepted)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self._buf = b""

    def line(self) -> bytes | None:
        """The next line without its end, ``None`` on a timeout; EOF is a DeviceError."""
        while b"\n" not in self._buf:
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                return None
            if not data:
                raise DeviceError("connection closed by the scanner")
            self._buf += data
        line, _, self._buf = self._buf.partition(b"\n")
        return line.rstrip(b"\r")

    def block(self) -> list[bytes] | None:
        """Lines up to the next empty line; ``None`` when nothing arrived in time."""
        out: list[bytes] = []
        while True:
            line = self.line()
            if line is None:
                if not out:
                    return None
                continue  # a block is finished once begun
            if line == b"":
                return out
            out.append(line)


class ScipConnection:
    """An open connection streaming scans (see the module)."""

    def __init__(self, sock: socket.socket, frame_id: str, topic: str, max_garbled: int,
                 timeout_s: float) -> None:
        self._sock = sock
        self._lines = _Lines(sock)
        self._frame, self._topic, self._max_garbled = frame_id, topic, max_garbled
        self.garbled = 0
        self._in_row = 0
        self._last_raw: int | None = None
        self._wraps = 0
        sock.settimeout(timeout_s)
        self._command(b"SCIP2.0", allow=(b"0", b"00", b"0E"))
        self.params = ScipParameters.parse(self._command(b"PP"))
        p = self.params
        self._command(b"MD" + f"{p.amin:04d}{p.amax:04d}01000".encode(), allow=(b"00",))

    def _command(self, cmd: bytes, allow: Sequence[bytes] = (b"00",)) -> list[bytes]:
        self._sock.sendall(cmd + b"\n")
        for _ in range(8):  # scans of an earlier MD may still come first
            block = self._lines.block()
            if block is None:
                raise DeviceError(f"SCIP {cmd.decode()}: no reply")
            if block and block[0] == cmd:
                status = block[1][:2] if len(block) > 1 else b""
                if status not in allow and block[1][:-1] not in allow:
                    raise DeviceError(f"SCIP {cmd.decode()}: status {status.decode()!r}")
                return block[2:]
        raise DeviceError(f"SCIP {cmd.decode()}: no reply among the scans")

    def read(self, timeout_s: float) -> Sequence[Reading]:
        self._sock.settimeout(timeout_s)
        block = self._lines.block()
        if block is None:
            return ()
        scan = self._scan(block)
        if scan is None:
            self.garbled += 1
            self._in_row += 1
            if self._in_row > self._max_garbled:
                raise DeviceError(f"SCIP: {self._in_row} garbled blocks in a row")
            return ()
        self._in_row = 0
        return (Reading(self._topic, scan),)

    def _scan(self, block: list[bytes]) -> LaserScan | None:
        if len(block) < 3 or not block[0].startswith(b"MD") or block[1][:2] != b"99":
            return None
        for line in block[1:]:
            if len(line) < 2 or checksum(line[:-1]) != line[-1:]:
                return None
        try:
            raw_stamp = decode_number(block[2][:-1])
            data = b"".join(line[:-1] for line in block[3:])
            p = self.params
            n = p.amax - p.amin + 1
            if len(data) != 3 * n:
                return None
            codes = np.frombuffer(data, np.uint8).astype(np.int64) - 0x30
            if codes.min() < 0 or codes.max() > 0x3F:
                return None
            codes = codes.reshape(n, 3)
            mm = (codes[:, 0] << 12) | (codes[:, 1] << 6) | codes[:, 2]
        except ValueError:
            return None
        if self._last_raw is not None and raw_stamp < self._last_raw - (1 << 23):
            self._wraps += 1
        self._last_raw = raw_stamp
        stamp_ns = (raw_stamp + (self._wraps << 24)) * 1_000_000
        ranges = np.where((mm < p.dmin_mm) | (mm > p.dmax_mm), np.inf,
                          mm / 1000.0).astype(np.float32)
        inc = 2 * math.pi / p.ares
        return LaserScan(stamp_ns, self._frame, (p.amin - p.afrt) * inc, inc, ranges,
                         np.zeros_like(ranges), p.dmin_mm / 1000.0, p.dmax_mm / 1000.0)

    def close(self) -> None:
        try:
            self._sock.sendall(b"QT\n")
        except OSError:
            pass
        finally:
            self._sock.close()


@dataclass(frozen=True, slots=True)
class ScipDevice:
    """A Hokuyo on ``host:port``, its scans on ``topic`` in ``frame_id``; ``rate_hz`` is
    the expected scan rate (40 Hz for the UTM-30LX)."""

    host: str = "192.168.0.10"
    port: int = DEFAULT_PORT
    name: str = "laser"
    topic: str = LASER_SCAN
    frame_id: str = LASER_FRAME
    rate_hz: float = 40.0
    connect_timeout_s: float = 2.0
    max_garbled: int = 10

    @property
    def expected(self) -> Mapping[str, float | None]:
        return {self.topic: self.rate_hz}

    @property
    def metadata(self) -> Mapping[str, str]:
        return {f"device.{self.name}": f"scip tcp://{self.host}:{self.port}"}

    def connect(self) -> ScipConnection:
        try:
            sock = socket.create_connection((self.host, self.port),
                                            timeout=self.connect_timeout_s)
        except OSError as err:
            raise DeviceError(f"SCIP {self.host}:{self.port}: "
                              f"{err.strerror or err}") from err
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        try:
            return ScipConnection(sock, self.frame_id, self.topic, self.max_garbled,
                                  self.connect_timeout_s)
        except (DeviceError, OSError):
            sock.close()
            raise


def open_scip_source(host: str = "192.168.0.10", port: int | str = DEFAULT_PORT,
                     name: str = "laser", topic: str = LASER_SCAN,
                     frame_id: str = LASER_FRAME, rate_hz: float | str = 40.0) -> ScipDevice:
    """A Hokuyo laser scanner (UTM-30LX) over SCIP 2.0 on TCP ``host:port``: continuous
    distance scans on ``topic`` (a live device: record it with ``kejia record --robot``;
    alone with ``--source scip``)."""
    return ScipDevice(host, int(port), name, topic, frame_id, float(rate_hz))
