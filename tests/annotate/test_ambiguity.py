"""Attachment ambiguity: the two readings differ in grounding, uniform weights toss a
coin, learned weights pick the gold (low) attachment."""

from __future__ import annotations

from annotate.ambiguity import (
    ambiguous_examples,
    attachment_accuracy,
    learn_attachment,
    uniform_parser,
)
from pipeline.grounding import ground
from pipeline.language import SemanticParser, parse_lf
from tests.annotate.kbs import random_kb


def _examples() -> list:
    scenes = [(f"k{i}", random_kb(i, 10)) for i in range(6)]
    return ambiguous_examples(scenes, seed=0, per_scene=2)


def test_examples_are_ambiguous_with_a_gold_reading() -> None:
    exs = _examples()
    assert len(exs) >= 6
    assert {e.family for e in exs} == {"attach-pp", "attach-rc"}
    assert exs == _examples()  # deterministic
    parser = SemanticParser.default()
    for ex in exs[:4]:
        assert ex.kb is not None
        assert sorted(ground(parse_lf(ex.lf), ex.kb)) == list(ex.grounding)
        readings = {p.lf for p in parser.parse(ex.sentence, k=8) if not p.skipped}
        groundings = {tuple(sorted(ground(lf, ex.kb))) for lf in readings}
        assert len(readings) >= 2 and len(groundings) >= 2  # the choice matters


def test_learned_weights_resolve_what_uniform_weights_cannot() -> None:
    exs = _examples()
    train, test = exs[: len(exs) // 2], exs[len(exs) // 2:]
    uniform = uniform_parser(SemanticParser.default())
    before = attachment_accuracy(uniform, test)
    assert before.ties == before.n and before.accuracy == 0.5
    learned, epochs = learn_attachment(uniform, train, epochs=3)
    assert epochs[0][1] >= 1  # the perceptron errs first, then the weights fix it
    after = attachment_accuracy(learned, test)
    assert after.ties == 0
    assert after.accuracy - before.accuracy >= 0.2
    assert learned.weight("attach:high") < 0
