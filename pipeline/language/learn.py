"""Learning a parser from (sentence, logical form) pairs.

Two parts, after Zettlemoyer & Collins (2005, 2007):

**GENLEX** (lexical induction, :mod:`pipeline.language.induction`). When the parser
cannot derive an example's gold LF, or can only by skipping words, candidate entries are
proposed for the n-grams of the sentence that hold a word the parser could not use
(words no entry knows, or words a parse skipped; n-grams of up to
``TrainConfig.max_ngram`` words), each paired with every *template* of
:data:`TEMPLATES` filled with the predicates of the gold LF (``beverage := N : lambda x.
drink(x)``). Candidates are tried in tiers: n-grams of unknown words first, then
n-grams with up to two known words (and the known function words next to a focus word),
then any. The sentence is parsed again with a tier's candidates, constrained to the gold
LF's predicates; each candidate costs a little score
(:func:`~pipeline.language.induction.candidate_weight`: more for every known word it
covers and for a long phrase with a known word, less for a phrase strongly associated
with its predicate over the training set), and a stacked modifier costs more while
searching (``_SEARCH_ATTACH_HIGH``), so that GENLEX chooses short, reusable entries and
coordination over stacking. The candidates used by the best parse that yields the gold
LF join the lexicon. Examples with few unknown words are processed first, in up to
``genlex_rounds`` rounds.

**Ranking** (averaged structured perceptron). For every example the best parse is
compared with the best parse yielding the gold LF; if they differ the weights move by
``phi(gold parse) - phi(best parse)``. The averaged weights are kept. Training stops
after ``epochs`` passes, or earlier after a pass without a mistake or without an update
(the mistakes left have no derivable gold parse).

After training, induced entries no correct parse of the training set uses are pruned.
The result is a :class:`~pipeline.language.parser.SemanticParser`: one model file
(``kejia.parser/1``) holding lexicon and weights.

Exact match (:func:`evaluate`) compares canonical LFs
(:func:`~pipeline.language.equality.lf_equal`).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

from pipeline.language.equality import canonical
from pipeline.language.errors import SentenceTooLongError
from pipeline.language.induction import (
    ALWAYS_ALLOWED,
    LOGICAL_TEMPLATES,
    TEMPLATES,
    Cooccurrence,
    candidate_weight,
    genlex,
)
from pipeline.language.lexicon import LexEntry
from pipeline.language.lf_text import parse_lf
from pipeline.language.parser import Parse, SemanticParser
from pipeline.language.terms import Term, predicates
from pipeline.language.tokens import tokenize

__all__ = [
    "LOGICAL_TEMPLATES",
    "TEMPLATES",
    "Evaluation",
    "SentenceLF",
    "TrainConfig",
    "TrainReport",
    "evaluate",
    "genlex",
    "train",
]

# while searching, a modifier of an already modified noun costs this much: GENLEX then
# explains "X left of Y and behind Z" with a coordination, not with "and" as a relative
# pronoun stacking a second modifier on X (which would teach the perceptron high attachment)
_SEARCH_ATTACH_HIGH = -0.5
_TIERS = (0, 2, None)  # known words allowed in a candidate n-gram, tried in this order


@dataclass(frozen=True, slots=True)
class SentenceLF:
    """A sentence and its gold logical form, for training or testing a parser.

    ``family`` names its phrasing (for held-out reports). (The dataset's richer record,
    with grounding and KB, is :class:`annotate.dataset.Example`.)
    """

    sentence: str
    lf: Term
    family: str | None = None

    @classmethod
    def of(cls, sentence: str, lf_text: str, family: str | None = None) -> SentenceLF:
        return cls(sentence, parse_lf(lf_text), family)


@dataclass(frozen=True, slots=True)
class TrainConfig:
    epochs: int = 5
    seed: int = 0
    k: int = 10
    genlex: bool = True
    max_ngram: int = 6
    search_beam: int = 48
    max_candidates: int = 1500
    genlex_rounds: int = 3
    prune: bool = True


@dataclass(frozen=True, slots=True)
class Evaluation:
    n: int
    correct: int
    no_parse: int
    by_family: tuple[tuple[str, int, int], ...] = ()  # (family, correct, n)

    @property
    def accuracy(self) -> float:
        return self.correct / self.n if self.n else 0.0

    def to_json_dict(self) -> dict[str, object]:
        return {"n": self.n, "correct": self.correct, "accuracy": round(self.accuracy, 4),
                "no_parse": self.no_parse,
                "by_family": {f: {"correct": c, "n": m} for f, c, m in self.by_family}}


@dataclass(frozen=True, slots=True)
class TrainReport:
    parser: SemanticParser
    induced: tuple[str, ...]  # lexicon lines added
    epochs: tuple[tuple[int, int, int], ...] = field(default=())  # (epoch, mistakes, n)


def _is_gold(p: Parse, gold: Term) -> bool:
    return p.lf == gold  # Parse.lf is canonical


def _phi(p: Parse) -> dict[str, float]:
    return {f: float(c) for f, c in p.features}


def _parses(parser: SemanticParser, sentence: str, k: int) -> list[Parse]:
    """The ``k`` best parses; none for a sentence beyond the parser's bounds (it counts
    as not parsed in training and evaluation instead of stopping them)."""
    try:
        return parser.parse(sentence, k=k)
    except SentenceTooLongError:
        return []


def _best_gold(parser: SemanticParser, sentence: str, gold: Term, k: int, beam: int,
               parses: Sequence[Parse]) -> Parse | None:
    for p in parses:
        if _is_gold(p, gold):
            return p
    allowed = frozenset(p.name for p in predicates(gold)) | ALWAYS_ALLOWED
    try:
        constrained = parser.parse_chart(sentence, k, allowed_predicates=allowed,
                                         beam=beam).parses
    except SentenceTooLongError:
        return None
    for p in constrained:
        if _is_gold(p, gold):
            return p
    return None


def _induce(ex: SentenceLF, gold: Term, parser: SemanticParser, weights: dict[str, float],
            focus: set[str], cfg: TrainConfig, max_skipped: int | None = None,
            cooc: Cooccurrence | None = None) -> list[LexEntry]:
    """The candidates of the best gold parse, trying short n-grams over unknown words first."""
    existing = {e.key for e in parser.lexicon.unique_entries()}
    chosen: tuple[int, float, list[LexEntry]] | None = None
    for max_known in _TIERS:
        cands = [c for c in genlex(ex.sentence, gold, parser, cfg.max_ngram, focus, max_known)
                 if c.key not in existing]
        if not cands or len(cands) > cfg.max_candidates:
            continue
        trial_w = dict(weights)
        trial_w["attach:high"] = min(parser.weight("attach:high"), _SEARCH_ATTACH_HIGH)
        for c in cands:
            trial_w.setdefault(f"lex:{c.key}", candidate_weight(c, parser.lexicon, cooc))
        trial = SemanticParser(parser.lexicon.with_entries(cands), trial_w, parser.config)
        best = _best_gold(trial, ex.sentence, gold, cfg.k, cfg.search_beam, ())
        if best is None or (max_skipped is not None and len(best.skipped) >= max_skipped):
            continue
        cand_keys = {c.key: c for c in cands}
        new = [cand_keys[k] for k in _lex_keys(best) if k in cand_keys]
        if chosen is None or (len(best.skipped), -best.score) < (chosen[0], -chosen[1]):
            chosen = (len(best.skipped), best.score, new)
        if not best.skipped:
            break  # a later tier only adds longer candidates
    return chosen[2] if chosen is not None else []


def _lex_keys(p: Parse) -> list[str]:
    return [f[4:] for f, _ in p.features if f.startswith("lex:")]


def train(examples: Sequence[SentenceLF], parser: SemanticParser | None = None,
          config: TrainConfig | None = None,
          progress: Callable[[int, int, int], None] | None = None) -> TrainReport:
    """Induce entries and learn weights; deterministic in ``(examples, parser, config)``.

    ``progress(epoch, mistakes, n)`` is called after every epoch; with GENLEX on, it is
    first called as epoch 0 after lexical induction, ``mistakes`` being the examples that
    remain underivable.
    """
    cfg = config or TrainConfig()
    parser = parser or SemanticParser.default()
    gold_lfs = [canonical(e.lf) for e in examples]
    weights: dict[str, float] = dict(parser.weights)
    lexicon = parser.lexicon
    induced: dict[str, LexEntry] = {}
    current = parser

    # --- GENLEX: make every example derivable if the templates can. Examples with few
    # unknown words go first, so that their words are known when harder ones come.
    if cfg.genlex:
        def unknown(i: int) -> int:
            return sum(not lexicon.known_word(t) for t in tokenize(examples[i].sentence))

        cooc = Cooccurrence([e.sentence for e in examples], gold_lfs)
        pending = sorted(range(len(examples)),
                         key=lambda i: (unknown(i), len(examples[i].sentence), i))
        for _round in range(cfg.genlex_rounds):
            missed: list[int] = []
            for i in pending:
                ex, gold = examples[i], gold_lfs[i]
                parses = _parses(current, ex.sentence, cfg.k)
                found = next((p for p in parses if _is_gold(p, gold)), None)
                if found is not None and not found.skipped:
                    continue
                if found is not None:
                    # derivable only by skipping words: learn what the skipped words are
                    focus = set(found.skipped)
                    limit = len(found.skipped)
                else:
                    focus = {t for t in tokenize(ex.sentence) if not lexicon.known_word(t)}
                    if not focus and parses:
                        focus.update(parses[0].skipped)
                    if not focus:
                        focus = set(tokenize(ex.sentence))
                    limit = None
                new = _induce(ex, gold, current, weights, focus, cfg, limit, cooc)
                if not new:
                    missed.append(i)
                    continue
                for e in new:
                    induced[e.key] = e
                lexicon = lexicon.with_entries(new)
                current = SemanticParser(lexicon, weights, current.config)
            if not missed or len(missed) == len(pending):
                pending = missed
                break
            pending = missed
        if progress is not None:
            progress(0, len(pending), len(examples))

    # --- averaged perceptron
    rng = random.Random(cfg.seed)
    order = list(range(len(examples)))
    w = {f: current.weight(f) for f in weights} if weights else {}
    u: dict[str, float] = {}
    c = 1
    history: list[tuple[int, int, int]] = []
    for epoch in range(1, cfg.epochs + 1):
        rng.shuffle(order)
        mistakes = 0
        updated = False
        for idx in order:
            ex, gold = examples[idx], gold_lfs[idx]
            model = SemanticParser(lexicon, w, current.config)
            parses = _parses(model, ex.sentence, cfg.k)
            if not parses:
                c += 1
                continue
            if not _is_gold(parses[0], gold):
                mistakes += 1
                target = _best_gold(model, ex.sentence, gold, cfg.k, cfg.search_beam, parses)
                if target is not None:
                    delta = _phi(target)
                    for f, v in _phi(parses[0]).items():
                        delta[f] = delta.get(f, 0.0) - v
                    for f, d in delta.items():
                        if d:
                            updated = True
                            w[f] = model.weight(f) + d
                            u[f] = u.get(f, 0.0) + c * d
            c += 1
        history.append((epoch, mistakes, len(examples)))
        if progress is not None:
            progress(epoch, mistakes, len(examples))
        if mistakes == 0 or not updated:
            break  # converged: the remaining mistakes have no derivable gold parse
    averaged = {f: round(v - u.get(f, 0.0) / c, 6) for f, v in w.items()}
    model = SemanticParser(lexicon, averaged, current.config)

    # --- prune induced entries that no correct parse uses
    if cfg.prune and induced:
        used: set[str] = set()
        for ex, gold in zip(examples, gold_lfs, strict=True):
            parses = _parses(model, ex.sentence, cfg.k)
            for p in parses:
                if _is_gold(p, gold):
                    used.update(_lex_keys(p))
                    break
        unused = [k for k in induced if k not in used]
        if unused:
            model = SemanticParser(lexicon.without(unused),
                                   {f: v for f, v in averaged.items()
                                    if not (f.startswith("lex:") and f[4:] in unused)},
                                   current.config)
            for k in unused:
                del induced[k]
    return TrainReport(model, tuple(sorted(induced)), tuple(history))


def evaluate(parser: SemanticParser, examples: Iterable[SentenceLF]) -> Evaluation:
    """Exact-match accuracy of the best parse (canonical LF equality)."""
    n = correct = none = 0
    fam: dict[str, list[int]] = {}
    for ex in examples:
        n += 1
        parses = _parses(parser, ex.sentence, 1)
        ok = bool(parses) and parses[0].lf == canonical(ex.lf)
        none += not parses
        correct += ok
        if ex.family is not None:
            slot = fam.setdefault(ex.family, [0, 0])
            slot[0] += ok
            slot[1] += 1
    return Evaluation(n, correct, none,
                      tuple((f, v[0], v[1]) for f, v in sorted(fam.items())))
