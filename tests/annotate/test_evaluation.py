"""Grounding accuracy: what counts as right, and sentences beyond the parser's bounds."""

from __future__ import annotations

from dataclasses import replace

import pytest

from annotate.evaluation import grounding_accuracy
from annotate.generate import generate_scene_examples
from pipeline.kb import KnowledgeBase
from pipeline.language import SemanticParser


def test_accuracy_counts_right_and_wrong_and_survives_an_overlong_sentence(
        table1_kb: KnowledgeBase) -> None:
    examples = generate_scene_examples(table1_kb, "table1", seed=3)[:6]
    parser = SemanticParser.default()
    base = grounding_accuracy(parser, examples, lambda ex: table1_kb)
    assert base is not None and base > 0.5
    # A sentence of more known words than the parser reads counts as wrong, it does not
    # stop the evaluation; a wrong gold grounding counts as wrong too.
    long = replace(examples[0], sentence=" ".join(["the drink left of a food"] * 8))
    wrong = replace(examples[1], grounding=(99,))
    acc = grounding_accuracy(parser, [*examples, long, wrong], lambda ex: table1_kb)
    assert acc == pytest.approx(base * len(examples) / (len(examples) + 2))
