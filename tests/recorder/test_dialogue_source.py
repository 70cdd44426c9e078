"""Dialogue turns over the speech side's line protocol (TCP and Unix sockets)."""

from __future__ import annotations

import socket
import threading
from pathlib import Path

import pytest

from recorder.live.device import DeviceError, Rejected
from recorder.live.dialogue_source import DialogueDevice, parse_turn
from tests.recorder.live_helpers import TIMEOUT_S, speech_server


def test_parse_turn() -> None:
    t = parse_turn(b'{"speaker": "user", "text": "the red can", "confidence": 0.7, '
                   b'"stamp": 2.5}', 99)
    assert (t.capture_ns, t.speaker, t.text, t.confidence) == (2_500_000_000, "user",
                                                               "the red can", 0.7)
    robot = parse_turn(b'{"speaker": "robot", "text": "ok", "confidence": 0.2}', 99)
    assert robot.capture_ns == 99 and robot.confidence == 1.0  # the robot is sure of itself
    for bad, why in ((b"hello", "not JSON"), (b"[1]", "not a JSON object"),
                     (b'{"speaker": "cat", "text": "x"}', "speaker"),
                     (b'{"speaker": "user", "text": "x", "confidence": 2}', "confidence"),
                     (b'{"speaker": "user", "text": "x", "stamp": -1}', "stamp")):
        with pytest.raises(ValueError, match=why):
            parse_turn(bad, 0)


def _read_all(conn: object, n: int) -> list:
    got: list = []
    for _ in range(int(TIMEOUT_S / 0.05)):
        got += conn.read(0.05)  # type: ignore[attr-defined]
        if len(got) >= n:
            break
    return got


def test_tcp_turns_stamped_and_unstamped() -> None:
    lines = [b'{"speaker": "user", "text": "a", "confidence": 0.9, "stamp": 7.0}\n',
             b'{"speaker": "robot", "text": "b"}\n', b"garbage\n"]
    with speech_server(lines) as port:
        conn = DialogueDevice(port=port).connect()
        got = _read_all(conn, 3)
        conn.close()
    assert got[0].stamped and got[0].sample.capture_ns == 7_000_000_000
    assert not got[1].stamped and got[1].sample.text == "b"
    assert isinstance(got[2], Rejected) and "not JSON" in got[2].reason


def test_unix_socket_and_closed_connection(tmp_path: Path) -> None:
    path = str(tmp_path / "speech.sock")
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    server.listen(1)

    def serve() -> None:
        conn, _ = server.accept()
        conn.sendall(b'{"speaker": "user", "text": "hi"}\n')
        conn.close()  # the speech side goes away

    threading.Thread(target=serve, daemon=True).start()
    conn = DialogueDevice(path=path).connect()
    try:
        got = _read_all(conn, 1)
        assert got[0].sample.text == "hi"
        with pytest.raises(DeviceError, match="closed"):
            _read_all(conn, 99)
    finally:
        conn.close()
        server.close()
    with pytest.raises(DeviceError, match=r"speech\.sock"):
        DialogueDevice(path=path + ".missing").connect()
