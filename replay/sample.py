"""Where the embedded sample recording is found (``kejia demo`` without arguments).

The sample (``table1.mcap``, 6 MB) lives in the repository's ``recordings/`` folder and is
not installed with the package. :func:`sample_recording` looks, in order:

1. in the folder named by the environment variable ``KEJIA_RECORDINGS``;
2. in ``recordings/`` under the current folder (the root of a checkout);
3. in ``recordings/`` beside the installed ``replay`` package (an editable install or a
   source checkout).

It raises :class:`SampleNotFoundError` naming every place it looked and how to fix it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from replay.errors import ReplayError

__all__ = ["SAMPLE_NAME", "SampleNotFoundError", "sample_recording"]

SAMPLE_NAME = "table1.mcap"


class SampleNotFoundError(ReplayError):
    """The embedded sample recording is in none of the places looked at."""


def _candidates(env: Mapping[str, str], cwd: Path) -> list[Path]:
    places = []
    if env.get("KEJIA_RECORDINGS"):
        places.append(Path(env["KEJIA_RECORDINGS"]))
    places.append(cwd / "recordings")
    places.append(Path(__file__).resolve().parent.parent / "recordings")
    return places


def sample_recording(name: str = SAMPLE_NAME, *, env: Mapping[str, str] | None = None,
                     cwd: Path | None = None) -> Path:
    """The path of the sample recording ``name`` (see the module docstring)."""
    places = _candidates(os.environ if env is None else env, cwd or Path.cwd())
    for folder in places:
        if (folder / name).is_file():
            return folder / name
    looked = ", ".join(str(p) for p in dict.fromkeys(places))
    raise SampleNotFoundError(
        f"the sample recording {name} is not in {looked}: give a recording "
        f"(kejia demo FILE.mcap), run from the root of a checkout, or set KEJIA_RECORDINGS "
        "to the folder that holds it")
