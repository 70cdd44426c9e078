"""kejia.cli's error handling: one line with the ``kejia CMD: error:`` prefix, never a bare
``[Errno N]``; bugs keep their traceback."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

import recorder.cat
from kejia.cli import _message, _prog, main


@pytest.mark.parametrize(("err", "text"), [
    (FileNotFoundError(2, "No such file or directory", "x.mcap"),
     "x.mcap: No such file or directory"),
    (PermissionError(13, "Permission denied", "/root/kb.json"), "/root/kb.json: Permission denied"),
    (OSError(18, "Invalid cross-device link", "a.mcap", None, "b.mcap"),
     "a.mcap -> b.mcap: Invalid cross-device link"),
    (OSError(28, "No space left on device"), "No space left on device"),
    (OSError("plain message"), "plain message"),
])
def test_os_errors_name_the_file(err: OSError, text: str) -> None:
    assert _message(err) == text


def test_os_errors_of_a_command(monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    def fail(*args: object, **kwargs: object) -> None:
        raise FileNotFoundError(2, "No such file or directory", "gone.mcap")

    monkeypatch.setattr(recorder.cat, "cat_messages", fail)
    assert main(["cat", "gone.mcap"]) == 1
    assert capsys.readouterr().err == "kejia cat: error: gone.mcap: No such file or directory\n"


def test_bugs_are_not_hidden(monkeypatch: pytest.MonkeyPatch) -> None:
    def bug(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(recorder.cat, "cat_messages", bug)
    with pytest.raises(ZeroDivisionError):
        main(["cat", "x.mcap"])


def test_the_prefix_names_the_action_of_a_group() -> None:
    assert _prog(argparse.Namespace(command="annotate", action="train")) == (
        "kejia annotate train")
    assert _prog(argparse.Namespace(command="cat")) == "kejia cat"


def test_the_dispatcher_imports_no_package() -> None:
    """kejia.cli looks the packages' root errors up lazily: importing it loads none of them
    (a package that is broken, or slow to import, affects only the commands that use it)."""
    code = ("import sys, kejia.cli; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('recorder', 'sim', 'pipeline', 'replay', 'annotate')))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert out.strip() == "[]"
