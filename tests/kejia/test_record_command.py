"""``kejia record`` (with a registered test source and, once it exists, the simulator),
``kejia info`` and ``kejia recover`` through the dispatcher."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from mcap.reader import make_reader

from kejia.cli import main
from recorder import topics as T
from recorder.sources import SOURCES, register_source
from tests.recorder.synthetic import SyntheticSource


@pytest.fixture
def synthetic_source():  # type: ignore[no-untyped-def]
    register_source("synthetic-test", lambda seed="0", **_: SyntheticSource(int(seed),
                                                                             kinect_hz=5))
    yield "synthetic-test"
    SOURCES.pop("synthetic-test", None)


def test_record_with_options(tmp_path: Path, synthetic_source: str,
                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "s.mcap"
    code = main(["record", "--source", synthetic_source, "--duration", "2.2", "-o", str(out),
                 "--rgb", "jpeg", "--depth", "png", "--compression", "lz4",
                 "--topics", f"{T.KINECT_RGB},{T.KINECT_DEPTH},{T.DIALOGUE}",
                 "--split-duration", "1", "--log-clock", "capture", "--fsync"])
    assert code == 0
    captured = capsys.readouterr()
    assert "recording" in captured.err and "wrote" in captured.out
    files = sorted(tmp_path.glob("s_*.mcap"))
    assert [f.name for f in files] == ["s_000.mcap", "s_001.mcap", "s_002.mcap"]
    topics, schemas = set(), set()
    for f in files:
        with open(f, "rb") as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
            assert {c.compression for c in summary.chunk_indexes} == {"lz4"}
            for schema, channel, _m in reader.iter_messages():
                topics.add(channel.topic)
                schemas.add((channel.topic, schema.name))
    assert topics == {T.KINECT_RGB, T.KINECT_DEPTH, T.DIALOGUE, T.DIALOGUE_LOG}
    assert (T.KINECT_RGB, "foxglove.CompressedImage") in schemas


def test_record_errors_are_one_line(tmp_path: Path, synthetic_source: str,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    code = main(["record", "--source", synthetic_source, "--duration", "1",
                 "-o", str(blocker / "x.mcap"), "--quiet"])
    assert code == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a-file" in err[0] and "Traceback" not in err[0]
    assert main(["record", "--source", "no-such-source", "--duration", "1",
                 "-o", str(tmp_path / "x.mcap")]) == 1
    assert "unknown source" in capsys.readouterr().err
    assert main(["record", "--source", synthetic_source, "--duration", "1", "--quiet",
                 "-o", str(tmp_path / "x.mcap"), "--topics", "/nope"]) == 1
    assert not (tmp_path / "x.mcap").exists()


def test_record_creates_missing_folders(tmp_path: Path, synthetic_source: str) -> None:
    out = tmp_path / "new" / "deeper" / "x.mcap"
    assert main(["record", "--source", synthetic_source, "--duration", "0.5", "--quiet",
                 "-o", str(out)]) == 0
    assert out.exists()


def test_record_refuses_an_existing_file_unless_overwrite(
        tmp_path: Path, synthetic_source: str, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "existing.mcap"
    out.write_bytes(b"precious")
    assert main(["record", "--source", synthetic_source, "--duration", "0.5", "--quiet",
                 "-o", str(out)]) == 1
    assert "exists (pass --overwrite" in capsys.readouterr().err
    assert out.read_bytes() == b"precious"
    assert main(["record", "--source", synthetic_source, "--duration", "0.5", "--quiet",
                 "--overwrite", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89MCAP0\r\n"


@pytest.mark.parametrize("bad", ["nan", "inf", "-1", "0", "x"])
def test_invalid_duration_touches_nothing(tmp_path: Path, synthetic_source: str, bad: str
                                          ) -> None:
    # issue 7, case 3: `--duration nan -o existing.mcap` truncated the file first
    out = tmp_path / "existing.mcap"
    out.write_bytes(b"precious")
    with pytest.raises(SystemExit) as exc:
        main(["record", "--source", synthetic_source, "--duration", bad, "--overwrite",
              "-o", str(out)])
    assert exc.value.code == 2
    assert out.read_bytes() == b"precious"


def test_invalid_options_touch_nothing(tmp_path: Path, synthetic_source: str) -> None:
    out = tmp_path / "existing.mcap"
    out.write_bytes(b"precious")
    for extra in (["--queue", "0"], ["--topics", "/nope"], ["--mirror", "/tf"]):
        assert main(["record", "--source", synthetic_source, "--duration", "1", "--quiet",
                     "--overwrite", "-o", str(out), *extra]) == 1, extra
        assert out.read_bytes() == b"precious", extra


def test_a_second_writer_gets_a_clear_error(tmp_path: Path, synthetic_source: str,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    # issue 7, case 4: two recordings on one path both reported success
    from recorder.info import read_info
    from recorder.samples import DialogueTurn
    from recorder.writer import FixedLatency, Recorder, RecorderOptions

    out = tmp_path / "shared.mcap"
    with Recorder(out, options=RecorderOptions(clock=FixedLatency())) as first:
        first.write(T.DIALOGUE, DialogueTurn(10**18, "user", "hello", 1.0))
        assert main(["record", "--source", synthetic_source, "--duration", "0.5", "--quiet",
                     "--overwrite", "-o", str(out)]) == 1
        err = capsys.readouterr().err
        assert "being written by another recording" in err and str(out) in err
        first.write(T.DIALOGUE, DialogueTurn(10**18 + 1, "user", "still here", 1.0))
    info = read_info(out)
    assert info.has_summary and info.messages == 4  # two turns and their mirrors


def test_size_estimate_and_plurals(tmp_path: Path, synthetic_source: str,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["record", "--source", synthetic_source, "--duration", "1.5",
                 "-o", str(tmp_path / "s.mcap")]) == 0
    captured = capsys.readouterr()
    assert "expected size: about" in captured.err and "MB/s" in captured.err
    assert "rgb jpeg, depth raw, zstd" in captured.err  # the defaults
    assert " chunks to " in captured.out or " 1 chunk to " in captured.out
    assert "1 chunks" not in captured.out


def test_recover_command(tmp_path: Path, synthetic_source: str,
                         capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.mcap"
    assert main(["record", "--source", synthetic_source, "--duration", "2.5", "-o", str(out),
                 "--quiet"]) == 0
    data = out.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: len(data) // 2])
    capsys.readouterr()
    assert main(["recover", str(tmp_path / "cut.mcap")]) == 0
    text = capsys.readouterr().out
    assert "recovered" in text and "lost:" in text
    assert (tmp_path / "cut.recovered.mcap").exists()


@pytest.mark.slow
def test_record_sim_is_byte_identical(tmp_path: Path) -> None:
    digests = []
    for name in ("a.mcap", "b.mcap"):
        assert main(["record", "--sim", "table1", "--duration", "0.5", "--seed", "1",
                     "--quiet", "-o", str(tmp_path / name)]) == 0
        digests.append(hashlib.sha256((tmp_path / name).read_bytes()).hexdigest())
    assert digests[0] == digests[1]


_TERM_CHILD = r"""
import sys
from kejia.cli import main
from recorder.sources import register_source
from tests.recorder.synthetic import SyntheticSource
register_source("synthetic", lambda **_: SyntheticSource(0, kinect_hz=10, camera1394=False))
sys.exit(main(["record", "--source", "synthetic", "--duration", "60", "--realtime",
               "-o", sys.argv[1]]))
"""


def test_sigterm_closes_the_recording_cleanly(tmp_path: Path) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    from recorder.info import read_info

    repo = Path(__file__).resolve().parents[2]
    out = tmp_path / "term.mcap"
    child = subprocess.Popen([sys.executable, "-c", _TERM_CHILD, str(out)], cwd=repo,
                             env={**os.environ, "PYTHONPATH": str(repo)},
                             stderr=subprocess.PIPE, text=True)
    assert child.stderr is not None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and "recording" not in child.stderr.readline():
        pass
    time.sleep(1.0)
    child.send_signal(signal.SIGTERM)
    assert child.wait(60) == 130
    info = read_info(out)
    assert info.has_summary and info.messages > 0  # finished, not truncated
    assert "recorder_stats" in dict(info.metadata)
