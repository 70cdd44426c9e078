"""Our chart parser and nltk.ccg on the same (compiled) lexicon give the same LF sets."""

from __future__ import annotations

import pytest

from pipeline.language import ParserConfig, SemanticParser, seed_lexicon

pytest.importorskip("nltk.ccg")

from tests.pipeline.language.nltk_bridge import NltkParser

SENTENCES = [
    "the drink to the right of a food",
    "the food to the left of a drink",
    "I want the drink which is to the left of a food",
    "the food is below a box",
    "tell me what objects are on the table",
    "give me the ice tea on top of the porridge",
    "the drink behind the can which is right of a box",
    "bring me the snack in front of the bottle that is left of the water",
    "which drink is behind the pretz",
    "I would like the box above a can",
    "the amsa",
]


@pytest.fixture(scope="module")
def parsers() -> tuple[SemanticParser, NltkParser]:
    lex = seed_lexicon()
    # all readings: a wide beam, no skipping (nltk cannot skip words)
    ours = SemanticParser(lex, {}, ParserConfig(beam=1000, skipping=False))
    return ours, NltkParser(lex)


@pytest.mark.parametrize("sentence", SENTENCES)
def test_same_logical_forms(parsers: tuple[SemanticParser, NltkParser], sentence: str) -> None:
    ours, ref = parsers
    mine = {p.lf for p in ours.parse(sentence, k=1000) if p.category != "PP"}
    theirs = ref.lf_set(sentence)
    assert theirs, "nltk found no parse"
    assert mine == theirs
