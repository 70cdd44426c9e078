"""``kejia cat``, ``filter``, ``merge``, ``compress`` and ``sources`` through the dispatcher."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kejia.cli import build_parser, main
from tests.recorder.editing import SAMPLE, chunk_compressions, messages

MINE = ("cat", "filter", "merge", "compress", "sources")


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture(scope="module")
def part(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sample's first 0.7 s without its large images."""
    out = tmp_path_factory.mktemp("cli") / "part.mcap"
    assert main(["filter", str(SAMPLE), "-o", str(out), "--end", "0.7",
                 "--exclude", "/camera1394/image,/sim/ground_truth"]) == 0
    return out


def test_cat_text_and_json_lines(capsys: pytest.CaptureFixture[str], part: Path) -> None:
    code, out, _ = _run(capsys, "cat", str(part))
    lines = out.splitlines()
    assert code == 0 and len(lines) == len(messages(part))
    assert all(line.split(" ", 2)[1].startswith("/") for line in lines)
    code, out, _ = _run(capsys, "cat", str(SAMPLE), "--topics", "/dialogue", "--json",
                        "--start", "1", "--end", "2")
    rows = [json.loads(line) for line in out.splitlines()]
    assert code == 0 and [r["data"]["speaker"] for r in rows] == ["robot", "user"]
    assert set(rows[0]) == {"topic", "schema", "log_time", "publish_time", "sequence", "data"}
    _, again, _ = _run(capsys, "cat", str(SAMPLE), "--topics", "/dialogue", "--json",
                       "--start", "1", "--end", "2")
    assert again == out  # byte-identical across runs


def test_filter_merge_compress_round_trip(capsys: pytest.CaptureFixture[str], part: Path,
                                          tmp_path: Path) -> None:
    a, b, ab = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "ab.mcap"
    code, out, _ = _run(capsys, "filter", str(part), "-o", str(a), "--end", "0.3")
    assert code == 0 and out.startswith("wrote ") and str(a) in out
    assert _run(capsys, "filter", str(part), "-o", str(b), "--start", "0.3")[0] == 0
    code, out, _ = _run(capsys, "merge", str(a), str(b), "-o", str(ab), "--compression", "lz4")
    assert code == 0 and messages(ab) == messages(part)
    assert chunk_compressions(ab) == {"lz4"}
    raw, back = tmp_path / "raw.mcap", tmp_path / "back.mcap"
    code, out, _ = _run(capsys, "compress", str(part), "-o", str(raw), "--rgb", "raw",
                        "--depth", "raw")
    assert code == 0 and "re-encoded 8 images" in out
    assert _run(capsys, "compress", str(raw), "-o", str(back), "--depth", "png",
                "--rgb", "jpeg", "--jpeg-quality", "95", "--compression", "none")[0] == 0
    rows = messages(back)
    assert [r[:1] + r[6:9] for r in rows] == [r[:1] + r[6:9] for r in messages(part)]
    assert {r[1] for r in rows if r[0] in ("/kinect/rgb", "/kinect/depth")} == {
        "foxglove.CompressedImage"}


def test_errors_have_the_prefix_and_name_the_value(capsys: pytest.CaptureFixture[str],
                                                   part: Path, tmp_path: Path) -> None:
    missing = tmp_path / "nope.mcap"
    cases = [
        (("cat", str(missing)), "kejia cat: error: cannot read", str(missing)),
        (("filter", str(missing), "-o", str(tmp_path / "x.mcap")), "kejia filter: error:",
         str(missing)),
        (("filter", str(part), "-o", str(tmp_path / "x.mcap"), "--topics", "/kinect/rbg"),
         "kejia filter: error: --topics: topic /kinect/rbg not in", str(part)),
        (("filter", str(part), "-o", str(tmp_path / "x.mcap"), "--start", "60"),
         "kejia filter: error: start 60 s is after the last message", str(part)),
        (("merge", str(part), "-o", str(tmp_path / "x.mcap")),
         "kejia merge: error: merge needs at least two input files, got 1", ""),
        (("compress", str(part), "-o", str(tmp_path / "no" / "such" / "x.mcap"), "--rgb",
          "raw", "--jpeg-quality", "0"), "kejia compress: error:", "jpeg_quality"),
        (("cat", str(tmp_path)), "kejia cat: error:", "holds no .mcap files"),
    ]
    for argv, prefix, named in cases:
        code, _, err = _run(capsys, *argv)
        assert code == 1, argv
        assert err.startswith(prefix) and named in err and len(err.splitlines()) == 1, err
        assert "Errno" not in err and "Traceback" not in err
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize("bad", ["soon", "-2", "3ms", "1.5ns"])
def test_bad_times_are_usage_errors(capsys: pytest.CaptureFixture[str], part: Path,
                                    tmp_path: Path, bad: str) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["filter", str(part), "-o", str(tmp_path / "x.mcap"), f"--start={bad}"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert f"kejia filter: error: argument --start: time {bad!r}" in err or (
        f"kejia filter: error: argument --start: not a time: {bad!r}" in err)


def test_the_input_is_never_the_output(capsys: pytest.CaptureFixture[str], part: Path,
                                       tmp_path: Path) -> None:
    copy = tmp_path / "copy.mcap"
    copy.write_bytes(part.read_bytes())
    before = copy.read_bytes()
    for argv in (("filter", str(copy), "-o", str(copy)),
                 ("compress", str(copy), "-o", str(copy), "--rgb", "raw"),
                 ("merge", str(part), str(copy), "-o", str(copy))):
        code, _, err = _run(capsys, *argv)
        assert code == 1 and f"the output {copy} is the input {copy}" in err
    assert copy.read_bytes() == before


def test_a_failed_filter_keeps_the_existing_output(capsys: pytest.CaptureFixture[str],
                                                   part: Path, tmp_path: Path) -> None:
    damaged = tmp_path / "damaged.mcap"
    data = bytearray(part.read_bytes())
    data[len(data) // 2: len(data) // 2 + 256] = bytes(256)  # inside the chunks
    damaged.write_bytes(bytes(data))
    out = tmp_path / "kept.mcap"
    out.write_bytes(b"an earlier result")
    code, _, err = _run(capsys, "filter", str(damaged), "-o", str(out))
    assert code == 1 and err.startswith("kejia filter: error:") and str(damaged) in err
    assert out.read_bytes() == b"an earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["damaged.mcap", "kept.mcap"]


def test_sources_lists_the_registry(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, "sources")
    assert code == 0 and out.startswith("sim  (sim.source:open_sim_source)")
    code, out, _ = _run(capsys, "sources", "--json")
    rows = json.loads(out)
    assert code == 0 and rows[0]["name"] == "sim" and "scene=" in rows[0]["options"]


def test_help_texts_state_defaults() -> None:
    """Every option of these commands that has a default says which."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in MINE:
        command = sub.choices[name]  # type: ignore[index]
        for action in command._actions:
            if not action.option_strings or action.dest == "help":
                continue
            assert action.help, f"kejia {name} {action.option_strings[0]} has no help"
            if action.required or action.const is True:  # required, or a flag
                continue
            assert "default" in action.help, f"kejia {name} {action.option_strings[0]}"


def test_split_recordings_warn_about_missing_parts(capsys: pytest.CaptureFixture[str],
                                                  part: Path, tmp_path: Path) -> None:
    folder = tmp_path / "rec"
    folder.mkdir()
    for i, (start, end) in enumerate([("0", "0.2"), ("0.2", "0.4"), ("0.4", "0.7")]):
        assert main(["filter", str(part), "-o", str(folder / f"rec_{i:03d}.mcap"),
                     "--start", start, "--end", end]) == 0
    (folder / "rec_001.mcap").unlink()
    capsys.readouterr()
    for argv in (("cat", str(folder), "--topics", "/dialogue"),
                 ("filter", str(folder), "-o", str(tmp_path / "f.mcap")),
                 ("merge", str(folder), "-o", str(tmp_path / "m.mcap")),
                 ("compress", str(folder), "-o", str(tmp_path / "c.mcap"))):
        code, _, err = _run(capsys, *argv)
        assert code == 0
        assert err.startswith(f"kejia {argv[0]}: warning: split recording") and (
            "1 part missing (rec_001.mcap)" in err), err
