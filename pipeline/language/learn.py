"""Learning a parser from (sentence, logical form) pairs.

Two parts, after Zettlemoyer & Collins (2005, 2007):

**GENLEX** (lexical induction). When the parser cannot derive an example's gold LF, or
can only by skipping words, new entries are proposed for the n-grams of the sentence
that the parser could not use (words no entry knows, or words a parse skipped; n-grams
of up to ``TrainConfig.max_ngram`` words containing one): each n-gram is paired with every
*template* of :data:`TEMPLATES`, the templates mentioning a predicate filled with the
predicates of the gold LF (``beverage := N : lambda x. drink(x)``); a known phrase with
one or two inserted words gets the known phrase's entries (``to the left hand side of``
as ``to the left of``). Candidates are tried in tiers: n-grams of unknown words and
insertions first, then n-grams with up to two known words, then any. The sentence is
parsed again with a tier's candidates (each costs a little score, more for every known
word it covers), constrained to the gold LF's predicates; the candidates used by the
best parse that yields the gold LF join the lexicon. Examples with few unknown words are
processed first, in up to ``genlex_rounds`` rounds.

**Ranking** (averaged structured perceptron). For every example the best parse is
compared with the best parse yielding the gold LF; if they differ the weights move by
``phi(gold parse) - phi(best parse)``. The averaged weights are kept.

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

from pipeline.language.ccg import parse_category
from pipeline.language.equality import canonical
from pipeline.language.errors import SentenceTooLongError
from pipeline.language.lexicon import LexEntry, Lexicon
from pipeline.language.lf_text import parse_lf
from pipeline.language.operators import NEAR, NEXT, SIGNATURES, rank_order
from pipeline.language.parser import Parse, SemanticParser
from pipeline.language.terms import Const, Term, predicates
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

# (category, semantics); "{u}" is filled with each unary, "{r}" with each binary predicate.
TEMPLATES: tuple[tuple[str, str], ...] = (
    ("N", "lambda x. {u}(x)"),
    ("PP/NP", "lambda g. lambda x. exists y. {r}(x, y) & g(y)"),
    ("NP/N", "lambda f. f"),
    ("NP/NP", "lambda f. f"),
    ("N/N", "lambda f. f"),
    ("PP/PP", "lambda p. p"),
    ("S[req]/NP", "lambda f. f"),
    ("S[req]/S[req]", "lambda s. s"),
    ("S[req]\\S[req]", "lambda s. s"),
    ("(S[dcl]\\NP)/PP", "lambda p. lambda f. lambda x. f(x) & p(x)"),
    ("S[dcl]/NP", "lambda f. f"),
    ("(N\\N)/(S[dcl]\\NP)", "lambda v. lambda f. v(f)"),
    ("S[q]/S[q]", "lambda s. s"),
    ("S[q]/NP", "lambda f. f"),
    ("(S[q]/(S[dcl]\\NP))/N", "lambda f. lambda v. v(f)"),
    ("S[count]/NP", "lambda f. f"),
    ("(S[count]/(S[dcl]\\NP))/N", "lambda f. lambda v. v(f)"),
    ("S[yn]/NP", "lambda f. f"),
    ("REL", "lambda w. lambda x. {r}(w, x)"),
    ("(RC\\NP)/REL", "lambda r. lambda g. lambda x. exists w. g(w) & r(w, x)"),
    ("(N\\N)/RC", "lambda v. lambda f. lambda x. f(x) & v(x)"),
)

# Templates of the logical constants (pipeline.language.operators), proposed when the gold
# LF uses the constant: (constant, category, semantics); "{k}" is filled with each rank
# predicate of the gold LF, "{n}" with each of its rank positions.
LOGICAL_TEMPLATES: tuple[tuple[str, str, str], ...] = (
    ("not", "NP/NP", "lambda g. lambda x. not(g(x))"),
    ("not", "PP/PP", "lambda p. lambda x. not(p(x))"),
    ("not", "(NP\\NP)/NP", "lambda g. lambda f. lambda x. f(x) & not(g(x))"),
    ("or", "(NP\\NP)/NP", "lambda g. lambda f. lambda x. or(f(x), g(x))"),
    ("or", "(N\\N)/N", "lambda g. lambda f. lambda x. or(f(x), g(x))"),
    ("or", "(PP\\PP)/PP", "lambda q. lambda p. lambda x. or(p(x), q(x))"),
    ("between", "((PP/NP)/CONJ)/NP",
     "lambda g. lambda c. lambda h. lambda x. exists y. exists z. between(x, y, z) & g(y) & h(z)"),
    ("between", "CONJ", "lambda x. object(x)"),
    ("rank", "N/N", "lambda f. lambda x. {k}(x, f, 1)"),
    ("rank", "(N/DIR)/N", "lambda f. lambda d. d(f, {n})"),
    ("rank", "DIR", "lambda f. lambda k. lambda x. {k}(x, f, k)"),
    ("rank_ref", "(N\\N)/NP", "lambda g. lambda f. lambda x. exists z. g(z) & {k}(x, f, 1, z)"),
)

# While searching, each induced entry costs this, plus more for every word it covers that
# the lexicon already knows: prefer few, short entries over unknown words.
_CANDIDATE_WEIGHT = -0.2
_KNOWN_WORD_WEIGHT = -0.3
_TIERS = (0, 2, None)  # known words allowed in a candidate n-gram, tried in this order
_ALWAYS_ALLOWED = frozenset({"object", "thing"})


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
    search_beam: int = 16
    max_candidates: int = 400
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


def _gold_predicates(lf: Term) -> tuple[list[str], list[str]]:
    unary: dict[str, None] = {}
    binary: dict[str, None] = {}
    for p in predicates(lf):
        if p.name in SIGNATURES and p.name not in (NEAR, NEXT):
            continue  # logical constants have their own templates
        (unary if len(p.args) == 1 else binary)[p.name] = None
    return list(unary), list(binary)


def _logical_templates(lf: Term) -> list[tuple[str, str]]:
    """(category, semantics) of :data:`LOGICAL_TEMPLATES` for the constants ``lf`` uses."""
    used: set[str] = set()
    ranks: dict[str, None] = {}
    ref_ranks: dict[str, None] = {}
    positions: dict[str, None] = {}
    for p in predicates(lf):
        order = rank_order(p.name)
        if order is not None:
            (ref_ranks if len(p.args) == 4 else ranks)[p.name] = None
            if len(p.args) >= 3 and isinstance(p.args[2], Const):
                positions[p.args[2].name] = None
        elif p.name in SIGNATURES:
            used.add(p.name)
    out: list[tuple[str, str]] = []
    for trigger, cat, sem in LOGICAL_TEMPLATES:
        if trigger == "rank":
            if "{n}" in sem:
                out.extend((cat, sem.format(n=n)) for n in positions if ranks)
            else:
                out.extend((cat, sem.format(k=k)) for k in ranks)
        elif trigger == "rank_ref":
            out.extend((cat, sem.format(k=k)) for k in ref_ranks)
        elif trigger in used:
            out.append((cat, sem))
    return out


def genlex(sentence: str, lf: Term, parser: SemanticParser, max_ngram: int = 6,
           focus: Iterable[str] | None = None, max_known: int | None = None) -> list[LexEntry]:
    """Candidate entries for ``sentence`` from :data:`TEMPLATES` and ``lf``'s predicates.

    Only n-grams containing a word of ``focus`` are proposed (default: the words no entry
    of ``parser`` knows), with at most ``max_known`` words the lexicon knows (default:
    any). Known phrases with one or two inserted words ("to the left hand side of") get
    the known phrase's entries whatever ``max_known``.
    """
    tokens = tokenize(sentence, limit=parser.config.max_chars)[: parser.config.max_tokens * 2]
    focus_set = set(focus) if focus is not None else {
        t for t in tokens if not parser.lexicon.known_word(t)}
    if not focus_set:
        return []
    unary, binary = _gold_predicates(lf)
    # the gold LF's logical constants first: candidates tie in score, and the chart's beam
    # keeps the first of equal items
    sems: list[tuple[str, str]] = _logical_templates(lf)
    for cat, sem in TEMPLATES:
        if "{u}" in sem:
            sems.extend((cat, sem.format(u=u)) for u in unary)
        elif "{r}" in sem:
            sems.extend((cat, sem.format(r=r)) for r in binary)
        else:
            sems.append((cat, sem))
    parsed = [(parse_category(c), parse_lf(s)) for c, s in sems]
    allowed = frozenset(p.name for p in predicates(lf)) | _ALWAYS_ALLOWED
    out: list[LexEntry] = []
    seen: set[str] = set()
    n = len(tokens)
    for i in range(n):
        for j in range(i + 1, min(n, i + max_ngram) + 1):
            words = tuple(tokens[i:j])
            hits = sum(w in focus_set for w in words)
            if not hits:
                continue
            # a known phrase with one or two inserted words: "to the left hand side of"
            for core in _deletions(words):
                for e, _ in parser.lexicon.lookup(core):
                    if _fits(e.semantics, allowed):
                        cand = LexEntry(words, e.category, e.semantics, "genlex")
                        if cand.key not in seen:
                            seen.add(cand.key)
                            out.append(cand)
            if max_known is not None and sum(
                    parser.lexicon.known_word(w) for w in words) > max_known:
                continue
            for tcat, tsem in parsed:
                e = LexEntry(words, tcat, tsem, "genlex")
                if e.key not in seen:
                    seen.add(e.key)
                    out.append(e)
    return out


def _deletions(words: tuple[str, ...]) -> list[tuple[str, ...]]:
    """``words`` without one inner run of one or two words (at least two words kept)."""
    out = []
    for length in (1, 2):
        for i in range(1, len(words) - length):
            core = words[:i] + words[i + length:]
            if len(core) >= 2:
                out.append(core)
    return out


def _fits(sem: Term, allowed: frozenset[str]) -> bool:
    return all(p.name in allowed for p in predicates(sem))


def _candidate_weight(entry: LexEntry, lexicon: Lexicon) -> float:
    known = sum(lexicon.known_word(w) for w in entry.words)
    return _CANDIDATE_WEIGHT + _KNOWN_WORD_WEIGHT * known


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
    allowed = frozenset(p.name for p in predicates(gold)) | _ALWAYS_ALLOWED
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
            focus: set[str], cfg: TrainConfig, max_skipped: int | None = None
            ) -> list[LexEntry]:
    """The candidates of the best gold parse, trying short n-grams over unknown words first."""
    existing = {e.key for e in parser.lexicon.unique_entries()}
    chosen: tuple[int, float, list[LexEntry]] | None = None
    for max_known in _TIERS:
        cands = [c for c in genlex(ex.sentence, gold, parser, cfg.max_ngram, focus, max_known)
                 if c.key not in existing]
        if not cands or len(cands) > cfg.max_candidates:
            continue
        trial_w = dict(weights)
        for c in cands:
            trial_w.setdefault(f"lex:{c.key}", _candidate_weight(c, parser.lexicon))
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
                new = _induce(ex, gold, current, weights, focus, cfg, limit)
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
                            w[f] = model.weight(f) + d
                            u[f] = u.get(f, 0.0) + c * d
            c += 1
        history.append((epoch, mistakes, len(examples)))
        if progress is not None:
            progress(epoch, mistakes, len(examples))
        if mistakes == 0:
            break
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
