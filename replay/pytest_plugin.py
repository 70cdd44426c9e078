"""A pytest plugin: every recording with a golden file becomes a test case.

``pytest -p replay.pytest_plugin recordings/`` collects each ``NAME.golden.json`` of the
folders pytest is given (or of ``--replay-golden DIR``) as one test that replays the
recordings the golden file names with the configuration it records, and fails with the
readable differences (:func:`replay.golden.compare_summaries`). Rewrite a golden file
after an intended change with ``kejia replay NAME.mcap --expect NAME.golden.json
--update-golden`` (plus the options it was made with).

Inside a test suite, :func:`replay.golden.golden_cases` parametrises a test the same way
(``tests/replay/test_golden_recordings.py`` does so for ``recordings/``).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from replay.golden import GOLDEN_SUFFIX, GoldenCase, check_golden, golden_cases

__all__ = ["GoldenFile", "GoldenItem", "pytest_addoption", "pytest_collect_file"]


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--replay-golden", action="append", default=[], metavar="DIR",
                     help="also collect the golden replay files (*.golden.json) of DIR")


class GoldenItem(pytest.Item):
    """One golden replay."""

    def __init__(self, *, case: GoldenCase, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.case = case

    def runtest(self) -> None:
        differences = check_golden(self.case)
        if differences:
            raise GoldenMismatch(self.case, differences)

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException],
                     style: Any = None) -> str:
        if isinstance(excinfo.value, GoldenMismatch):
            return str(excinfo.value)
        return str(super().repr_failure(excinfo))

    def reportinfo(self) -> tuple[Path, int, str]:
        return self.case.golden, 0, f"golden replay {self.case.name}"


class GoldenMismatch(AssertionError):
    def __init__(self, case: GoldenCase, differences: list[str]) -> None:
        lines = "\n".join(f"  {d}" for d in differences)
        n = len(differences)
        super().__init__(f"{case.golden}: {n} difference{'s' if n != 1 else ''} (golden -> "
                         f"now):\n{lines}")


class GoldenFile(pytest.File):
    def collect(self) -> Iterator[GoldenItem]:
        for case in golden_cases(self.path.parent):
            if case.golden == self.path:
                yield GoldenItem.from_parent(self, name=case.name, case=case)


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> GoldenFile | None:
    if file_path.name.endswith(GOLDEN_SUFFIX):
        return GoldenFile.from_parent(parent, path=file_path)  # type: ignore[no-any-return]
    return None


def pytest_collection_modifyitems(session: pytest.Session, config: pytest.Config,
                                  items: list[pytest.Item]) -> None:
    for folder in config.getoption("--replay-golden") or []:
        for case in golden_cases(folder):
            items.append(GoldenItem.from_parent(session, name=f"golden:{case.name}",
                                                case=case))
