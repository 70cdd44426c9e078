"""Every recording of recordings/ with a golden file replays to it (CI runs these)."""

from __future__ import annotations

import pytest

from replay.golden import GoldenCase, check_golden, golden_cases
from tests.conftest import RECORDINGS

CASES = golden_cases(RECORDINGS)


def test_the_sample_has_a_golden_file() -> None:
    assert "table1" in [c.name for c in CASES]


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_recording_replays_to_its_golden_file(case: GoldenCase) -> None:
    differences = check_golden(case)
    assert not differences, (
        f"{case.golden} (rewrite after an intended change with: kejia replay "
        f"{case.recordings[0]} --expect {case.golden} --update-golden):\n"
        + "\n".join(differences))
