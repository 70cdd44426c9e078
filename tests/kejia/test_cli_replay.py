"""kejia replay / diff on the sample: digest, outputs, golden checks, errors."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from kejia.cli import main
from pipeline.language.lexicon import seed_lexicon_text
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"
GOLDEN = RECORDINGS / "table1.golden.json"


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _digest(out: str) -> str:
    m = re.search(r"digest: (sha256:[0-9a-f]{64})", out)
    assert m is not None, out
    return m.group(1)


def test_replay_prints_transcript_plan_and_digest_and_writes_outputs(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, _ = _run(capsys, "replay", str(SAMPLE), "-o", str(tmp_path / "d.mcap"),
                        "--summary", str(tmp_path / "s.json"))
    assert code == 0
    assert "R: Ok, you want the porridge. I will fetch it for you." in out
    assert "plan (turn 3, give 3): grasp(6,0)" in out
    assert (tmp_path / "d.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert (tmp_path / "s.json").read_bytes() == GOLDEN.read_bytes()


def test_two_runs_and_a_run_with_two_jobs_are_byte_identical(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    digests, derived = [], []
    for i, extra in enumerate(([], [], ["--jobs", "2"], ["--rate", "200"])):
        out = tmp_path / f"d{i}.mcap"
        code, text, _ = _run(capsys, "replay", str(SAMPLE), *extra, "-o", str(out))
        assert code == 0
        derived.append(out.read_bytes())
        digests.append(_digest(text))
    assert len(set(digests)) == 1 and len(set(derived)) == 1


def test_a_batch_of_one_writes_its_table(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    code, out, _ = _run(capsys, "replay", str(SAMPLE), "--table", str(tmp_path / "t"),
                        "-o", str(tmp_path / "derived"))
    assert code == 0 and "1 of 1 recording replayed" in out
    assert (tmp_path / "t.parquet").is_file() and (tmp_path / "t.csv").is_file()
    assert (tmp_path / "derived" / "table1.derived.mcap").is_file()
    assert _digest("digest: " + out.split()[2]) in out


def test_expect_passes_on_the_golden_file(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = _run(capsys, "replay", str(SAMPLE), "--expect", str(GOLDEN), "--quiet")
    assert code == 0 and "as expected" in out


def test_a_changed_planner_option_fails_expect_naming_it(
        capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(capsys, "replay", str(SAMPLE), "--expect", str(GOLDEN), "--quiet",
                        "--planner-option", "prune=false")
    assert code == 1
    assert "config: planner_config.prune: true -> false" in err
    # the movable objects: the target and its blockers only, or every object
    assert re.search(r"plan 1 \(turn 3, target 3\): stats\.\w+: 4 -> 8", err), err


def test_a_changed_lexicon_fails_expect_naming_the_turn(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # "below" no longer in the lexicon: turn 3 is not understood, nothing is fetched
    text = "\n".join(line for line in seed_lexicon_text().splitlines()
                     if not line.startswith("below "))
    lexicon = tmp_path / "no_below.ccg"
    lexicon.write_text(text + "\n", encoding="utf-8")
    code, _, err = _run(capsys, "replay", str(SAMPLE), "--expect", str(GOLDEN), "--quiet",
                        "--model", str(lexicon))
    assert code == 1
    assert "config: parser.name: \"seed lexicon\" -> \"no_below.ccg\"" in err
    assert "turn 3 ('The food is below a box' at 3.300 s): reply:" in err
    assert "plan 1 (target 3): missing now" in err


def test_update_golden_rewrites_the_file(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    golden = tmp_path / "g.golden.json"
    code, _, _ = _run(capsys, "replay", str(SAMPLE), "--goal", "hold", "--expect",
                        str(golden), "--update-golden")
    assert code == 0 and golden.is_file()
    code, _, _ = _run(capsys, "replay", str(SAMPLE), "--goal", "hold", "--expect",
                        str(golden))
    assert code == 0


def test_diff_names_topic_message_and_field(capsys: pytest.CaptureFixture[str],
                                            tmp_path: Path) -> None:
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    assert _run(capsys, "replay", str(SAMPLE), "-o", str(a), "--quiet")[0] == 0
    assert _run(capsys, "replay", str(SAMPLE), "-o", str(b), "--quiet", "--goal", "hold")[0] == 0
    code, out, _ = _run(capsys, "diff", str(a), str(a))
    assert code == 0 and "the same messages" in out
    code, out, _ = _run(capsys, "diff", str(a), str(b))
    assert code == 1
    assert 'metadata replay: config.goal: "give" -> "hold"' in out
    assert "/plan message 1 at 3.300 s: steps[7]" in out


def test_damaged_input_names_file_and_offset_and_recover_replays_the_rest(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(SAMPLE.read_bytes()[:4_000_000])
    code, _, err = _run(capsys, "replay", str(cut))
    assert code == 1
    assert f"kejia replay: error: {cut}: damaged at byte" in err and "--skip-damaged" in err
    code, out, err = _run(capsys, "replay", str(cut), "--recover")
    assert code == 0
    assert "recovered:" in err and "U: I want food" in out


def test_demo_on_a_damaged_file_fails_unless_asked_and_then_says_what_it_skipped(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    # issue 7: `kejia demo` had no way to use what is intact of a damaged recording
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(SAMPLE.read_bytes()[:4_000_000])
    code, out, err = _run(capsys, "demo", str(cut))
    assert code == 1 and not out
    assert f"kejia demo: error: {cut}: damaged at byte" in err and "--skip-damaged" in err
    # the ground truth's KB: this is about the damage, not perception (quicker)
    code, out, err = _run(capsys, "demo", str(cut), "--skip-damaged", "--ground-truth")
    assert code == 0
    assert "kejia demo: recovered:" in err and "U: I want food" in out


def test_usage_errors(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _run(capsys, "replay", str(SAMPLE), "--update-golden")
    assert code == 1 and "--update-golden needs --expect" in err
    code, _, err = _run(capsys, "replay", str(SAMPLE), "--planner-option", "fast")
    assert code == 1 and "KEY=VALUE" in err
