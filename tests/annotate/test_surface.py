"""The public surface of :mod:`annotate` (lazy: importing its errors loads nothing else)."""

from __future__ import annotations

import importlib

import pytest

import annotate


def test_lazy_names_are_the_defining_modules_objects() -> None:
    assert set(annotate._LAZY) | {"AnnotateError"} == set(annotate.__all__)
    for name, where in annotate._LAZY.items():
        assert getattr(annotate, name) is getattr(importlib.import_module(where), name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = annotate.nothing  # type: ignore[attr-defined]


def test_main_verbs_work_together(table1_kb) -> None:
    from annotate import GeneratorConfig, generate_scene_examples

    examples = generate_scene_examples(table1_kb, "t1", config=GeneratorConfig(
        descriptions_per_object=1, paraphrases=1, holdout=None))
    assert examples and all(ex.kb is table1_kb for ex in examples)
