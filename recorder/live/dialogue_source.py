"""Dialogue turns from the ASR and the speech output over a local socket, as a live device.

The speech side serves a line protocol on a local socket (TCP ``host:port``, or a Unix
socket ``path``); the recorder connects and reads one JSON object per line::

    {"speaker": "user", "text": "give me the ice tea", "confidence": 0.87, "stamp": 1712.25}
    {"speaker": "robot", "text": "which one?"}

``speaker`` is ``user`` (the ASR) or ``robot`` (the speech output); ``confidence`` the
ASR confidence in [0, 1] (default 1.0; always 1.0 for the robot); ``stamp`` the end of
the utterance in seconds of the speech system's clock (optional: the arrival otherwise),
synchronised to the recording clock like any device stamp. A line that is not such an
object is rejected (counted, the first reported) and the connection goes on; a closed
connection is a gap, reconnected with back-off. The same turns can come from a ROS 2
``std_msgs/String`` topic through :mod:`recorder.live.zenoh_source` (one topic per
speaker, as in ``kejia import``'s mapping).
"""

from __future__ import annotations

import json
import math
import socket
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from recorder.live.device import DeviceError, Reading, Rejected
from recorder.samples import DialogueTurn
from recorder.topics import DIALOGUE

__all__ = ["DialogueConnection", "DialogueDevice", "open_dialogue_source", "parse_turn"]


def parse_turn(line: bytes, arrival_ns: int) -> DialogueTurn:
    """The turn of one protocol line (``ValueError`` naming the problem)."""
    try:
        obj = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"not JSON: {line[:60]!r}") from err
    if not isinstance(obj, dict):
        raise ValueError(f"not a JSON object: {line[:60]!r}")
    speaker, text = obj.get("speaker"), obj.get("text")
    if speaker not in ("user", "robot"):
        raise ValueError(f"speaker must be user or robot, not {speaker!r}")
    if not isinstance(text, str):
        raise ValueError(f"text must be a string, not {text!r}")
    conf = obj.get("confidence", 1.0)
    if (not isinstance(conf, int | float) or isinstance(conf, bool)
            or not 0.0 <= float(conf) <= 1.0):
        raise ValueError(f"confidence must be a number in [0, 1], not {conf!r}")
    stamp = obj.get("stamp")
    if stamp is None:
        ns = arrival_ns  # the caller's choice for unstamped turns
    elif isinstance(stamp, int | float) and not isinstance(stamp, bool) and \
            math.isfinite(stamp) and stamp >= 0:
        ns = round(float(stamp) * 1e9)
    else:
        raise ValueError(f"stamp must be seconds >= 0, not {stamp!r}")
    return DialogueTurn(ns, speaker, text, float(conf) if speaker == "user" else 1.0)


class DialogueConnection:
    """An open connection reading turns."""

    def __init__(self, sock: socket.socket, topic: str) -> None:
        self._sock, self._topic = sock, topic
        self._buf = b""

    def read(self, timeout_s: float) -> Sequence[Reading | Rejected]:
        self._sock.settimeout(timeout_s)
        try:
            data = self._sock.recv(65536)
        except TimeoutError:
            return ()
        if not data:
            raise DeviceError("the speech side closed the connection")
        arrival = time.time_ns()
        self._buf += data
        out: list[Reading | Rejected] = []
        while b"\n" in self._buf:
            line, _, self._buf = self._buf.partition(b"\n")
            if not line.strip():
                continue
            try:
                turn = parse_turn(line, -1)
                if turn.capture_ns < 0:  # no stamp: captured when it arrived
                    out.append(Reading(self._topic, replace(turn, capture_ns=arrival),
                                       stamped=False))
                else:
                    out.append(Reading(self._topic, turn))
            except ValueError as err:
                out.append(Rejected(self._topic, f"dialogue line: {err}"))
        if len(self._buf) > 1 << 20:
            raise DeviceError("dialogue line longer than 1 MiB")
        return out

    def close(self) -> None:
        self._sock.close()


@dataclass(frozen=True, slots=True)
class DialogueDevice:
    """The speech side's socket: ``path`` (Unix) or ``host:port`` (TCP)."""

    host: str = "127.0.0.1"
    port: int = 7450
    path: str | None = None
    name: str = "dialogue"
    topic: str = DIALOGUE
    stall_s: float | None = None  # turns are irregular: silence is no fault

    @property
    def expected(self) -> Mapping[str, float | None]:
        return {self.topic: None}

    @property
    def metadata(self) -> Mapping[str, str]:
        where = f"unix:{self.path}" if self.path else f"tcp://{self.host}:{self.port}"
        return {f"device.{self.name}": f"dialogue lines {where}"}

    def connect(self) -> DialogueConnection:
        try:
            if self.path:
                sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                try:
                    sock.connect(self.path)
                except OSError:
                    sock.close()
                    raise
            else:
                sock = socket.create_connection((self.host, self.port), timeout=2.0)
        except OSError as err:
            where = self.path or f"{self.host}:{self.port}"
            raise DeviceError(f"dialogue {where}: {err.strerror or err}") from err
        return DialogueConnection(sock, self.topic)


def open_dialogue_source(host: str = "127.0.0.1", port: int | str = 7450,
                         path: str | None = None, name: str = "dialogue") -> DialogueDevice:
    """Dialogue turns (user ASR with confidence, robot speech) as JSON lines from the
    speech side's local socket (host:port, or a Unix socket path; a live device: record
    with kejia record --robot)."""
    return DialogueDevice(host, int(port), path, name)
