"""Every example of the READMEs runs as written after the README's setup.

The shell blocks of ``README.md`` are extracted and every line (the ``kejia`` lines, the
lines that prepare their inputs, and every Python block) is run in order, in a temporary
copy of a clone's root (the sources linked, ``recordings/`` copied, ``.venv`` the one the
setup made), through ``bash -o pipefail`` after the activation line the README itself
gives (none: bare ``kejia`` is not on the PATH and those lines fail). Only durations are
changed, scaled down to keep it quick (``--duration``, ``--split-duration``,
``duration_s=``; ``--scenes N`` becomes at most 3 scenes); ``bash scripts/setup.sh &&`` is left
out (the venv is its result), and
so are the test suite and the benchmarks; ``rerun FILE`` opens a viewer, so only that
``rerun`` is on the PATH is checked. A line whose command is not in this build fails like
any other. ``recordings/README.md``'s regeneration example is run as written, into a
temporary folder instead of ``/tmp/x``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.conftest import REPO

SCALE = 0.02
"""Durations are multiplied by this (10 s -> 0.2 s)."""
TIMEOUT_S = 600

_FENCE = re.compile(r"^```(?P<lang>[a-z]*)\n(?P<body>.*?)^```", re.M | re.S)
_DURATION = re.compile(r"(--(?:split-)?duration[ =]|duration_s=)(\d+(?:\.\d+)?)")
_SCENES = re.compile(r"(--scenes[ =])(\d+)")
_FEW_SCENES = 3
_KEJIA = re.compile(r"(?:^|[|&;(]\s*|\.venv/bin/)kejia\b")
_ACTIVATE = re.compile(r"^(?:\.|source) \.venv/bin/activate\b")
_SETUP = "bash scripts/setup.sh && "
_SKIP = re.compile(r"-m pytest|benchmarks/|^\.ci/")  # the test suite and benchmarks: not examples


@dataclass(frozen=True, slots=True)
class Example:
    """One runnable example: where it is, its language and its text."""

    source: str
    line: int
    lang: str
    text: str


def examples(path: Path) -> list[Example]:
    """The shell commands (continuation lines joined, comment lines dropped) and the
    Python blocks of a Markdown file, in order."""
    text = path.read_text(encoding="utf-8")
    out = []
    for match in _FENCE.finditer(text):
        first = text.count("\n", 0, match.start("body")) + 1
        lang, body = match["lang"], match["body"]
        if lang == "python":
            out.append(Example(path.name, first, lang, body))
            continue
        if lang not in ("sh", "bash", "shell"):
            continue
        pending, start = "", 0
        for i, raw in enumerate(body.splitlines()):
            line = raw.rstrip()
            if not pending:
                start = first + i
                if not line.strip() or line.lstrip().startswith("#"):
                    continue
            if line.endswith("\\"):
                pending += line[:-1] + " "
                continue
            out.append(Example(path.name, start, "sh", pending + line))
            pending = ""
    return out


def scaled(text: str) -> str:
    """``text`` with every duration multiplied by :data:`SCALE`, and dataset sizes
    (``--scenes N``) cut to a few scenes."""
    text = _DURATION.sub(lambda m: f"{m[1]}{float(m[2]) * SCALE:g}", text)
    return _SCENES.sub(lambda m: f"{m[1]}{min(int(m[2]), _FEW_SCENES)}", text)


def _clone(tmp: Path) -> Path:
    """A stand-in for the root of a clone after the setup."""
    root = tmp / "clone"
    root.mkdir()
    for entry in REPO.iterdir():
        if entry.name in (".git", "recordings") or entry.name.startswith(".pytest"):
            continue
        (root / entry.name).symlink_to(entry)
    shutil.copytree(REPO / "recordings", root / "recordings")
    return root


def _run(root: Path, activation: str, command: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    script = f"{activation}\n{command}" if activation else command
    return subprocess.run(["bash", "-o", "pipefail", "-c", script], cwd=root, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S,
                          stdin=subprocess.DEVNULL)


def _failure(example: Example, command: str, result: subprocess.CompletedProcess[str]) -> str:
    tail = (result.stderr.strip() or result.stdout.strip()).splitlines()[-3:]
    return (f"{example.source}:{example.line}: exit {result.returncode}: {command}\n    "
            + "\n    ".join(tail))


def test_examples_are_extracted() -> None:
    found = examples(REPO / "README.md")
    shell = [e.text for e in found if e.lang == "sh"]
    assert any(_KEJIA.search(t) for t in shell)
    assert all(not t.endswith("\\") and "\n" not in t for t in shell)
    assert scaled("kejia record --duration 60 --split-duration 20 -o x.mcap") == (
        "kejia record --duration 1.2 --split-duration 0.4 -o x.mcap")
    assert scaled("record(src, 'a.mcap', duration_s=5)") == "record(src, 'a.mcap', duration_s=0.1)"
    assert scaled("kejia annotate generate --scenes 50 -o w.jsonl") == (
        "kejia annotate generate --scenes 3 -o w.jsonl")
    assert _KEJIA.search("printf 'a\\n' | kejia chat --kb x.json")
    assert _KEJIA.search(".venv/bin/kejia demo") and not _KEJIA.search("kejiax info")


@pytest.mark.slow
def test_readme_examples_run_as_written(tmp_path: Path) -> None:
    root = _clone(tmp_path)
    found = examples(REPO / "README.md")
    activation = next((e.text for e in found if e.lang == "sh" and _ACTIVATE.match(e.text)), "")
    failures, ran = [], 0
    for example in found:
        if example.lang == "python":
            command = f"python - <<'PYTHON'\n{scaled(example.text)}PYTHON"
        elif example.text.startswith("rerun "):
            command = "command -v rerun"  # it opens a viewer: check only that it is there
        elif _SKIP.search(example.text) or example.text == activation or (
                example.text.startswith(_SETUP) and not _KEJIA.search(example.text)):
            continue  # the setup, the test suite, benchmarks, the activation itself
        else:  # kejia, and the lines that prepare its inputs (e.g. head -c ... > cut.mcap)
            command = scaled(example.text.removeprefix(_SETUP))
        ran += 1
        try:
            result = _run(root, activation, command)
        except subprocess.TimeoutExpired:
            failures.append(f"{example.source}:{example.line}: timed out after {TIMEOUT_S} s: "
                            f"{command}")
            continue
        print(f"{example.source}:{example.line}: exit {result.returncode}: {command}")
        if result.returncode != 0:
            failures.append(_failure(example, command, result))
    assert ran >= 10
    assert not failures, (f"{len(failures)} of {ran} README examples fail:\n"
                          + "\n".join(failures))


@pytest.mark.slow
def test_recordings_readme_regenerates_the_sample(tmp_path: Path) -> None:
    from recorder.info import read_info

    root = _clone(tmp_path)
    elsewhere = tmp_path / "x"  # the example's /tmp/x: a folder that does not exist yet
    found = [e for e in examples(REPO / "recordings" / "README.md") if e.lang == "sh"]
    assert [e.text.split("#")[0].strip() for e in found] == [
        "bash recordings/regenerate.sh", "bash recordings/regenerate.sh /tmp/x"]
    for example in found:
        command = example.text.replace("/tmp/x", str(elsewhere))
        result = _run(root, "", command)
        assert result.returncode == 0, _failure(example, command, result)
    committed = read_info(REPO / "recordings" / "table1.mcap")
    for made in (root / "recordings" / "table1.mcap", elsewhere / "table1.mcap"):
        info = read_info(made)
        assert [(t.topic, t.schema, t.messages) for t in info.topics] == [
            (t.topic, t.schema, t.messages) for t in committed.topics]
