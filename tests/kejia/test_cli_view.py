"""kejia view --save and kejia replay --rerun on the sample; errors name the file."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from kejia.cli import main
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"


def _rows(path: Path) -> Counter[str]:
    from rerun.chunk import RrdReader

    rows: Counter[str] = Counter()
    for c in RrdReader(path).stream():
        rows[c.entity_path] += c.num_rows
    return rows


@pytest.mark.slow
def test_view_saves_an_rrd_of_sensors_and_stages(capsys: pytest.CaptureFixture[str],
                                                 tmp_path: Path) -> None:
    out = tmp_path / "sub" / "view.rrd"
    code = main(["view", str(SAMPLE), "--save", str(out), "--no-perception"])
    stdout = capsys.readouterr().out
    assert code == 0
    assert f"to {out} (recording id " in stdout
    rows = _rows(out)
    assert rows["/world/base_link/kinect_rgb/rgb"] == 22
    assert rows["/planning/steps"] > 0
    assert not [p for p in rows if p.startswith("/world/base_link/perception")]


@pytest.mark.slow
def test_replay_rerun_logs_beside_the_same_digest(capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path) -> None:
    assert main(["replay", str(SAMPLE), "--quiet"]) == 0
    plain = capsys.readouterr().out
    out = tmp_path / "replay.rrd"
    assert main(["replay", str(SAMPLE), "--quiet", "--rerun", str(out)]) == 0
    assert capsys.readouterr().out == plain  # the outputs do not depend on the viewer
    rows = _rows(out)
    assert rows["/kb/graph"] == 1 and rows["/dialogue/robot"] == 3
    assert rows["/world/base_link/laser/scan"] == 44


def test_view_of_a_missing_file_is_a_one_line_error(capsys: pytest.CaptureFixture[str],
                                                    tmp_path: Path) -> None:
    missing = tmp_path / "none.mcap"
    out = tmp_path / "v.rrd"
    code = main(["view", str(missing), "--save", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert err.startswith("kejia view: error: ") and "none.mcap" in err
    assert not out.exists()
    assert not list(tmp_path.glob("*.rrd"))  # no temporary file left behind


def test_save_serve_and_connect_exclude_each_other(capsys: pytest.CaptureFixture[str]
                                                   ) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["view", str(SAMPLE), "--save", "x.rrd", "--serve"])
    assert exc.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_view_foxglove_serves_a_window_and_ends(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["view", str(SAMPLE), "--foxglove", "--no-wait", "--end", "0.5", "--port", "0",
                 "--rate", "0"])
    out, err = capsys.readouterr()
    assert code == 0
    assert "serving ws://127.0.0.1:" in err
    assert out.startswith("served ") and " messages on 16 topics at ws://127.0.0.1:" in out


@pytest.mark.slow
def test_view_foxglove_stops_cleanly_on_ctrl_c() -> None:
    import re
    import signal
    import socket
    import subprocess
    import sys

    kejia = Path(sys.executable).parent / "kejia"
    proc = subprocess.Popen([str(kejia), "view", str(SAMPLE), "--foxglove", "--port", "0",
                             "--end", "0.5"], stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # waiting for a client
        match = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
        assert match, line
        port = int(match.group(1))
        socket.create_connection(("127.0.0.1", port), timeout=5).close()  # it listens
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 130
        assert "kejia view: interrupted" in proc.stderr.read()
    finally:
        proc.kill() if proc.poll() is None else None
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=5)


def test_view_foxglove_defaults_are_the_servers() -> None:
    from kejia.cli import build_parser
    from replay.foxglove_server import DEFAULT_HOST, DEFAULT_PORT

    args = build_parser().parse_args(["view", str(SAMPLE), "--foxglove"])
    assert (args.host, args.port, args.rate, args.no_wait) == (DEFAULT_HOST, DEFAULT_PORT,
                                                               1.0, False)
