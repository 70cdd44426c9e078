"""The public surfaces: ``pipeline.language``, ``pipeline.dialogue`` and ``pipeline``."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import pipeline
import pipeline.dialogue
import pipeline.language


@pytest.mark.parametrize("module", [pipeline, pipeline.language, pipeline.dialogue])
def test_every_public_name_resolves(module) -> None:
    assert len(set(module.__all__)) == len(module.__all__)
    for name in module.__all__:
        assert getattr(module, name) is not None, name


def test_lazy_names_are_the_defining_modules_objects() -> None:
    assert set(pipeline._LAZY) | {"KBError", "PipelineError"} == set(pipeline.__all__)
    for name, where in pipeline._LAZY.items():
        assert getattr(pipeline, name) is getattr(importlib.import_module(where), name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = pipeline.nothing  # type: ignore[attr-defined]


def test_importing_the_errors_loads_no_stage() -> None:
    code = ("import sys, pipeline.errors, annotate.errors; "
            "print(sorted(m for m in sys.modules if m.startswith(('pipeline.', 'annotate.'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "['annotate.errors', 'pipeline.errors']"


def test_the_language_names_are_one_concept_each() -> None:
    from pipeline.language import SentenceLF, UserAct
    from pipeline.language.learn import SentenceLF as Learned

    assert Learned is SentenceLF
    assert [a.value for a in UserAct] == ["request", "inform", "query", "count", "yesno"]
    assert not hasattr(pipeline.language, "Example")  # the dataset's record is annotate's
