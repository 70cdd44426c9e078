"""The generator's examples of the constructs beyond the paper (issue 13 B)."""

from __future__ import annotations

from collections import Counter

from annotate.generate import CONSTRUCT_FAMILIES, GeneratorConfig, generate_scene_examples
from pipeline.grounding import Grounder
from pipeline.language import SemanticParser, lf_equal, parse_lf
from replay.scenes import simulated_kbs


def test_constructs_are_generated_grounded_and_parsed() -> None:
    scenes = list(simulated_kbs(2, 0, 8, 10))
    plain = [e for sid, kb in scenes for e in generate_scene_examples(kb, sid, 0)]
    config = GeneratorConfig(constructs=CONSTRUCT_FAMILIES)
    both = [e for sid, kb in scenes for e in generate_scene_examples(kb, sid, 0, config)]
    extra = [e for e in both if e.family in CONSTRUCT_FAMILIES]
    assert [e for e in both if e not in extra] == plain  # the paper's examples unchanged
    families = Counter(e.family for e in extra)
    assert set(families) == set(CONSTRUCT_FAMILIES), families
    parser = SemanticParser.default()
    kbs = dict(scenes)
    right = 0
    for e in extra:
        assert Grounder(kbs[e.scene_id]).evaluate(parse_lf(e.lf)).decided, e
        best = parser.parse(e.sentence, k=1)
        right += bool(best) and lf_equal(best[0].lf, parse_lf(e.lf))
    assert right >= 0.9 * len(extra)
    assert {e.act for e in extra} >= {"request", "count", "yesno"}
