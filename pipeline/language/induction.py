"""GENLEX: candidate lexical entries for a (sentence, logical form) pair.

After Zettlemoyer & Collins (2005, 2007): the n-grams of the sentence (up to
``max_ngram`` words) that contain a word the parser could not use (the *focus*) are
paired with every template of :data:`TEMPLATES` (categories and semantics; the
templates mentioning a predicate are filled with the predicates of the gold LF) and of
:data:`LOGICAL_TEMPLATES` (the constants ``not``, ``or``, ``between``, ranks, when the
gold LF uses them). A known phrase with one or two inserted words gets the known
phrase's entries ("to the left hand side of" as "to the left of"); a known *function*
word next to a focus word may take a new category too ("of" in "left of"), but takes no
predicate; a known content word keeps its meaning.

The templates are compositional: a relation word ("left", "front" := ``REL``) is made a
preposition by what follows it ("of", "side of" := ``(PP/NP)\\REL``) after a prefix
("on the" := ``(PP/NP)/(PP/NP)``), and "and" coordinates relations
(``(PP\\PP)/PP``), so that a phrase no example has ("on the left side of") is derived
from the parts other examples teach.

:func:`candidate_weight` gives each candidate its starting weight for the search
(:func:`pipeline.language.learn.train` parses the sentence with the candidates and
keeps those of the best parse that yields the gold LF); :class:`Cooccurrence` is the
association of a phrase and a predicate over the training set, which that weight uses.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from pipeline.language.ccg import parse_category
from pipeline.language.lexicon import LexEntry, Lexicon
from pipeline.language.lf_text import parse_lf
from pipeline.language.operators import NEAR, NEXT, SIGNATURES, rank_order
from pipeline.language.parser import SemanticParser
from pipeline.language.terms import Const, Term, predicates
from pipeline.language.tokens import tokenize

__all__ = [
    "ALWAYS_ALLOWED",
    "LOGICAL_TEMPLATES",
    "TEMPLATES",
    "Cooccurrence",
    "candidate_weight",
    "genlex",
]

# (category, semantics); "{u}" is filled with each unary, "{r}" with each binary predicate.
TEMPLATES: tuple[tuple[str, str], ...] = (
    ("N", "lambda x. {u}(x)"),
    ("PP/NP", "lambda g. lambda x. exists y. {r}(x, y) & g(y)"),
    ("NP/N", "lambda f. f"),
    ("NP/NP", "lambda f. f"),
    ("N/N", "lambda f. f"),
    ("NP\\NP", "lambda f. f"),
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
    # compositional relation phrases: a relation word ("left", "front", "top" := REL)
    # made a preposition by what follows it ("of", "side of" := (PP/NP)\REL), after a
    # prefix ("to the", "on the", "in" := (PP/NP)/(PP/NP)): "on the left side of" is
    # derivable from "on the right side of" and "left of" although no example has it
    ("(PP/NP)\\REL", "lambda r. lambda g. lambda x. exists y. r(x, y) & g(y)"),
    ("(PP/NP)/(PP/NP)", "lambda p. p"),
    # coordination of relations: "left of a food and behind a box"
    ("(PP\\PP)/PP", "lambda q. lambda p. lambda x. p(x) & q(x)"),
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
_EXTRA_WORD_WEIGHT = -0.25  # per word of a candidate beyond its first
# times (2 a - 1), a the Dice association of the phrase with the entry's predicate
# (Cooccurrence): a phrase that comes with the predicate, and only with it, gains; a
# phrase that mostly comes without it loses (an entry without a predicate: neither)
_ASSOCIATION_WEIGHT = 0.25
ALWAYS_ALLOWED = frozenset({"object", "thing"})
_INSERTION = "genlex:insertion"  # source of a known phrase's entry given to a longer phrase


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
    lex = parser.lexicon
    allowed = frozenset(p.name for p in predicates(lf)) | ALWAYS_ALLOWED
    out: list[LexEntry] = []
    seen: set[str] = set()
    n = len(tokens)
    # a known function word next to a focus word may take a new category ("of" in "left
    # of", known from "one of the", as what makes the relation word "left" a preposition);
    # a known content word keeps its meaning, and so does a known noun of generic meaning
    # ("item" in "food item": a filler reading of it would make "food item that ..."
    # attach its relative clause to either noun)
    neighbours = set() if max_known == 0 else {
        i for i, t in enumerate(tokens) for d in (-1, 1)
        if 0 <= i + d < n and tokens[i + d] in focus_set and t not in focus_set
        and lex.known_word(t) and not lex.content_word(t) and not _known_noun(lex, t)}
    for i in range(n):
        for j in range(i + 1, min(n, i + max_ngram) + 1):
            words = tuple(tokens[i:j])
            hits = sum(w in focus_set for w in words)
            if not hits and not (j == i + 1 and i in neighbours):
                continue
            if j == i + 1 and _known_noun(lex, words[0]):
                # a known noun keeps its category alone ("item" as a filler would let a
                # relative clause after "food item" attach to either noun); in a longer
                # phrase ("food item") it may take one
                continue
            # a known phrase with one or two inserted words: "to the left hand side of"
            for core in _deletions(words):
                for e, _ in parser.lexicon.lookup(core):
                    if _fits(e.semantics, allowed):
                        cand = LexEntry(words, e.category, e.semantics, _INSERTION)
                        if cand.key not in seen:
                            seen.add(cand.key)
                            out.append(cand)
            if max_known is not None and sum(
                    parser.lexicon.known_word(w) for w in words) > max_known:
                continue
            # words the lexicon knows as function words ("of", "the") take no predicate
            function_only = all(lex.known_word(w) and not lex.content_word(w) for w in words)
            for tcat, tsem in parsed:
                if function_only and _has_content(tsem):
                    continue
                e = LexEntry(words, tcat, tsem, "genlex")
                if e.key not in seen:
                    seen.add(e.key)
                    out.append(e)
    return out


def _known_noun(lexicon: Lexicon, word: str) -> bool:
    """Whether the lexicon knows ``word`` alone as a noun (category ``N``)."""
    return any(str(c) == "N" for c in lexicon.categories_of((word,)))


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


def candidate_weight(entry: LexEntry, lexicon: Lexicon,
                     cooc: Cooccurrence | None = None) -> float:
    """The weight a candidate entry starts with while GENLEX searches (negative: every
    induced entry costs; a known word in it costs more, and every word beyond the first;
    the phrase's association with the predicate gains)."""
    known = sum(lexicon.known_word(w) for w in entry.words)
    w = _CANDIDATE_WEIGHT + _KNOWN_WORD_WEIGHT * known
    if entry.source != _INSERTION:
        w += _EXTRA_WORD_WEIGHT * (len(entry.words) - 1)  # prefer short entries
        if cooc is not None:
            assoc = cooc.association(entry)
            if assoc is not None:
                w += _ASSOCIATION_WEIGHT * (2.0 * assoc - 1.0)
    return w


class Cooccurrence:
    """How strongly a phrase and a predicate go together in the training examples: the
    Dice coefficient ``2 c(phrase, pred) / (c(phrase) + c(pred))`` over the examples
    holding the phrase and those whose gold LF has the predicate, after the
    co-occurrence initialisation of lexical weights of Kwiatkowski et al. (2010). It
    prefers the phrase that comes with the predicate and only with it ("front" for
    front_rel, "back" for behind_rel) over one that also comes without it ("in", of "in
    front of" and "in back of") and over a rare longer phrase ("than the package")."""

    __slots__ = ("_by_word", "_cache", "_pred_count", "_preds", "_tokens")

    def __init__(self, sentences: Sequence[str], lfs: Sequence[Term]) -> None:
        self._tokens = [tuple(tokenize(s)) for s in sentences]
        self._preds = [frozenset(p.name for p in predicates(lf)) for lf in lfs]
        self._pred_count: dict[str, int] = {}
        for ps in self._preds:
            for name in ps:
                self._pred_count[name] = self._pred_count.get(name, 0) + 1
        self._by_word: dict[str, set[int]] = {}
        for i, toks in enumerate(self._tokens):
            for t in toks:
                self._by_word.setdefault(t, set()).add(i)
        self._cache: dict[tuple[tuple[str, ...], str], float] = {}

    def association(self, entry: LexEntry) -> float | None:
        """The smallest association of ``entry``'s phrase with its content predicates
        (``None`` for an entry without one: the constants of logic, ``object``)."""
        return min((self._of(entry.words, p) for p in _content_predicates(entry.semantics)),
                   default=None)

    def _of(self, words: tuple[str, ...], pred: str) -> float:
        key = (words, pred)
        got = self._cache.get(key)
        if got is None:
            sets = [self._by_word.get(w, set()) for w in words]
            common = set.intersection(*sets) if sets else set()
            holding = [i for i in common if _contains(self._tokens[i], words)]
            both = sum(pred in self._preds[i] for i in holding)
            total = len(holding) + self._pred_count.get(pred, 0)
            got = 2.0 * both / total if total else 0.0
            self._cache[key] = got
        return got


def _content_predicates(sem: Term) -> list[str]:
    """The predicates of ``sem`` that say something of the world: not the generic
    ``object``, not the logical constants (but the relations ``near_rel``, ``next_rel``)."""
    return [p.name for p in predicates(sem) if p.name not in ALWAYS_ALLOWED
            and (p.name not in SIGNATURES or p.name in (NEAR, NEXT))]


def _has_content(sem: Term) -> bool:
    return bool(_content_predicates(sem))


def _contains(tokens: tuple[str, ...], words: tuple[str, ...]) -> bool:
    n = len(words)
    return any(tokens[i:i + n] == words for i in range(len(tokens) - n + 1))
