"""``kejia``'s lazy parser: a sub-command's options are declared only when it is chosen, and
are then the eager parser's options; ``kejia --help`` imports none of the packages."""

from __future__ import annotations

import argparse
import contextlib
import io
import subprocess
import sys

import pytest

from kejia.cli import COMMANDS, build_parser
from tests.conftest import REPO


def _sub(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:  # type: ignore[type-arg]
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))


def _options(parser: argparse.ArgumentParser) -> list[tuple[str, ...]]:
    return [tuple(a.option_strings) or (a.dest,) for a in parser._actions]


def _choose(parser: argparse.ArgumentParser, argv: list[str]) -> None:
    with contextlib.redirect_stderr(io.StringIO()), contextlib.suppress(SystemExit):
        parser.parse_known_args(argv)


def test_a_lazy_command_declares_its_options_only_when_chosen() -> None:
    lazy, eager = build_parser(lazy=True), build_parser()
    names = [n for n in COMMANDS if n in _sub(eager).choices]
    assert names and list(_sub(lazy).choices) == names
    for name in names:
        chosen, full = _sub(lazy).choices[name], _sub(eager).choices[name]
        assert _options(chosen) == [("-h", "--help")], name  # not declared yet
        _choose(lazy, [name])
        assert _options(chosen) == _options(full), name
        assert chosen.description == full.description


def test_lazy_and_eager_parse_the_same() -> None:
    for argv in (["plan", "--kb", "k.json", "--target", "3"], ["info", "--json", "a.mcap"],
                 ["annotate", "generate", "--scenes", "2", "-o", "w.jsonl"],
                 ["eval", "perception", "--scenes", "2", "--seed", "1"]):
        lazy, eager = vars(build_parser(lazy=True).parse_args(argv)), vars(
            build_parser().parse_args(argv))
        assert lazy.keys() == eager.keys(), argv
        for key in lazy:  # the ``run`` functions are the same; group parsers differ
            if not key.startswith("_"):
                assert lazy[key] == eager[key], (argv, key)
        assert lazy["_run"] is eager["_run"]


@pytest.mark.parametrize("argv", [["--help"], ["info", "--help"]])
def test_help_imports_no_package_it_does_not_need(argv: list[str]) -> None:
    code = ("import sys\nfrom kejia.cli import main\ntry:\n    main(sys.argv[1:])\n"
            "except SystemExit:\n    pass\n"
            "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code, *argv], cwd=REPO, capture_output=True,
                         text=True, check=True).stdout.split("\n")[-2].split()
    heavy = {"numpy", "scipy", "cv2", "open3d", "clingo", "polars", "pipeline", "sim",
             "annotate", "replay"}
    assert not heavy & set(out), sorted(heavy & set(out))
    assert "kejia" in out
