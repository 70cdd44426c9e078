"""The CCG semantic parser: a CKY chart over a lexicon, ranked by a linear model.

``SemanticParser.default().parse("I want the drink to the left of a food")`` returns
parses best first; each has the logical form, its text, the root category, the dialogue
act, a printable derivation and the words it skipped.

How it works
------------
1. :func:`~pipeline.language.tokens.tokenize` the text (at most
   ``ParserConfig.max_chars`` characters). Words no entry knows are skipped up front
   (each adds the feature ``skip:unknown``). A text longer than ``max_chars``, or with
   more than ``max_tokens`` known words, is rejected (:class:`SentenceTooLongError`),
   never cut.
2. CKY over the remaining tokens: lexical entries (multi-word ones included) fill the
   cells, the binary combinators of :mod:`pipeline.language.ccg` and the lexicon's unary
   rules combine them. Only when no item spans the whole sentence, a second pass lets a
   constituent absorb a neighbouring known word by skipping it (``skip:known``). Every
   cell keeps one item per (category, LF up to bound-variable names), the best-scoring,
   and at most ``beam`` items.
3. Items over the whole sentence with a root category (``N NP PP S[...]``) are parses;
   parses with equal canonical LFs (:func:`~pipeline.language.logic.canonical`) are merged,
   the best derivation kept. Each parse names its skipped words and, among them, the
   content words (:mod:`pipeline.language.content`); :attr:`Parse.complete` is true when
   there are none.

The score of a parse is ``w . phi``: ``phi`` counts the lexical entries used
(``lex:<entry>``), the rules (``rule:>``, ``rule:bare_noun``, ...), skipped words, plural
matches (``morph:plural``), the attachment of stacked modifiers (``attach:high``: a
modifier applied to an already modified noun) and the root (``root:NP``). Weights not
in the model take :data:`DEFAULT_WEIGHTS` (by feature, then by prefix up to ``:``), else 0.

Bounds: the chart work is at most ``O(max_tokens^3 * beam^2)`` combinations whatever the
input; :class:`ChartStats` reports the counters of one run.

The model (``kejia.parser/1``, JSON): ``{"format", "lexicon": [lines], "weights":
{feature: weight}, "config": {...}}``; see ``docs/language.md``. The parser turns it into
text and back (:meth:`SemanticParser.dumps`, :meth:`SemanticParser.loads`); reading and
writing model files is the caller's business.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from types import MappingProxyType
from typing import Any

from pipeline.language.acts import UserAct, act_of
from pipeline.language.ccg import (
    COMBINATORS,
    Category,
    Functor,
    Primitive,
    format_category,
)
from pipeline.language.content import content_words
from pipeline.language.display import display_lf
from pipeline.language.equality import alpha_normal, canonical
from pipeline.language.errors import LanguageError, ModelError, SentenceTooLongError
from pipeline.language.lexicon import LexEntry, Lexicon, seed_lexicon
from pipeline.language.lf_text import format_lf
from pipeline.language.terms import (
    Lambda,
    Pred,
    Term,
    Var,
    predicate_name,
    predicates,
)
from pipeline.language.tokens import tokenize

__all__ = [
    "DEFAULT_WEIGHTS",
    "MODEL_FORMAT",
    "ChartStats",
    "Derivation",
    "Parse",
    "ParseResult",
    "ParserConfig",
    "SemanticParser",
]

MODEL_FORMAT = "kejia.parser/1"

DEFAULT_WEIGHTS: Mapping[str, float] = MappingProxyType({
    "skip:unknown": -1.0,
    "skip:known": -1.5,
    "skip:truncated": -1.0,
    "morph:plural": -0.05,
    "rule:>": -0.01,
    "rule:<": -0.01,
    "rule:>B": -0.1,
    "rule:<B": -0.1,
    "rule": -0.02,  # unary rules
    "root:PP": -0.5,
    "attach:high": -0.05,  # prefer low attachment of a second modifier (late closure)
    "root:N": -0.01,
    "lex": 0.0,
})


@dataclass(frozen=True, slots=True)
class ParserConfig:
    """Bounds of the chart. ``max_chars`` of input are tokenised, ``max_tokens`` parsed.

    ``composition`` enables the composition combinators (``>B``, ``<B``); the seed
    grammar needs only application and its unary rules, so it is off by default.
    """

    max_chars: int = 2000
    max_tokens: int = 24
    beam: int = 12
    composition: bool = False
    skipping: bool = True

    def __post_init__(self) -> None:
        if self.max_tokens < 1 or self.beam < 1 or self.max_chars < 1:
            raise LanguageError("parser bounds must be positive")


@dataclass(frozen=True, slots=True)
class Derivation:
    """A derivation tree: ``rule`` is ``lex``, a combinator (``>``), a unary rule or ``skip``."""

    rule: str
    category: str
    lf_text: str
    words: tuple[str, ...] = ()
    children: tuple[Derivation, ...] = ()

    def lines(self, indent: str = "") -> list[str]:
        head = f"{indent}{self.category} : {self.lf_text}"
        if self.rule == "lex":
            head += f"   <- {' '.join(self.words)!r}"
        elif self.rule == "skip":
            head += f"   (skipping {' '.join(self.words)!r})"
        else:
            head += f"   ({self.rule})"
        out = [head]
        for c in self.children:
            out.extend(c.lines(indent + "  "))
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())

    def to_json_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"rule": self.rule, "category": self.category, "lf": self.lf_text}
        if self.words:
            d["words"] = list(self.words)
        if self.children:
            d["children"] = [c.to_json_dict() for c in self.children]
        return d


@dataclass(frozen=True, slots=True)
class Parse:
    """One ranked reading of a sentence."""

    lf: Term
    lf_text: str
    score: float
    category: str
    act: UserAct
    derivation: Derivation
    skipped: tuple[str, ...]
    features: tuple[tuple[str, int], ...] = ()
    skipped_content: tuple[str, ...] = ()

    @property
    def plural(self) -> bool:
        """The reading refers to every object of its set: a universal determiner ("all the
        drinks", "every can") made a plural noun phrase (``NP[pl]``) in the derivation."""
        todo = [self.derivation]
        while todo:
            d = todo.pop()
            if d.category == "NP[pl]":
                return True
            todo.extend(d.children)
        return False

    @property
    def complete(self) -> bool:
        """No content word was skipped (:mod:`pipeline.language.content`): the reading
        uses every noun, adjective, preposition, negation and quantifier of the text."""
        return not self.skipped_content

    def to_json_dict(self) -> dict[str, Any]:
        """The JSON form of ``kejia parse --json`` (``docs/language.md``)."""
        return {"lf": self.lf_text, "score": round(self.score, 6), "category": self.category,
                "act": self.act.value, "plural": self.plural, "skipped": list(self.skipped),
                "complete": self.complete, "skipped_content": list(self.skipped_content),
                "derivation": self.derivation.to_json_dict()}


@dataclass(frozen=True, slots=True)
class ChartStats:
    """Work counters of one parse (for bounded-work tests and the benchmark)."""

    tokens: int
    chart_tokens: int
    lexical_items: int
    combinations: int
    items: int
    truncated: bool


@dataclass(frozen=True, slots=True)
class ParseResult:
    parses: tuple[Parse, ...]
    tokens: tuple[str, ...]
    stats: ChartStats


_ROOTS = frozenset({"N", "NP", "PP", "S"})


class _Item:
    __slots__ = ("cat", "children", "feats", "key", "modified", "rule", "score", "sem",
                 "skipped", "words")

    def __init__(self, cat: Category, sem: Term, score: float, feats: tuple[str, ...],
                 rule: str, children: tuple[_Item, ...] = (), words: tuple[str, ...] = (),
                 skipped: tuple[str, ...] = ()) -> None:
        self.cat = cat
        self.sem = sem
        self.key = (cat, sem)
        self.score = score
        self.feats = feats
        self.rule = rule
        self.children = children
        self.words = words
        self.skipped = skipped
        self.modified = False  # carries a post-modifier (for the attachment feature)

    def derivation(self) -> Derivation:
        return Derivation(self.rule, format_category(self.cat), display_lf(self.sem, self.cat),
                          self.words, tuple(c.derivation() for c in self.children))


@dataclass(frozen=True, slots=True)
class SemanticParser:
    """A lexicon, feature weights and chart bounds. Immutable: training makes a new one."""

    lexicon: Lexicon
    weights: Mapping[str, float] = field(default_factory=dict)
    config: ParserConfig = field(default_factory=ParserConfig)

    # ------------------------------------------------------------ construction
    @classmethod
    def default(cls) -> SemanticParser:
        """The parser over the seed lexicon with the default weights."""
        return cls(seed_lexicon())

    @classmethod
    def loads(cls, text: str, name: str = "model") -> SemanticParser:
        """A parser from the text of a model (``kejia.parser/1`` JSON); errors name ``name``."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ModelError(f"parser model {name} is not valid JSON: {err}") from err
        except RecursionError as err:
            raise ModelError(f"parser model {name} is nested too deeply") from err
        return cls.from_json_dict(data, name=name)

    @classmethod
    def from_json_dict(cls, data: Any, name: str = "model") -> SemanticParser:
        """A parser from the JSON form of :meth:`to_json_dict`; errors name ``name``."""
        if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
            raise ModelError(f"{name} is not a parser model (expected format {MODEL_FORMAT!r})")
        lines = data.get("lexicon")
        if not isinstance(lines, list) or not all(isinstance(x, str) for x in lines):
            raise ModelError(f"{name}: 'lexicon' must be a list of lexicon lines")
        weights = data.get("weights", {})
        if not isinstance(weights, dict):
            raise ModelError(f"{name}: 'weights' must map feature names to numbers")
        config_data = data.get("config", {})
        if not isinstance(config_data, dict):
            raise ModelError(f"{name}: 'config' must be an object of parser bounds")
        try:
            w = {str(k): float(v) for k, v in weights.items()}
            config = ParserConfig(**config_data)
        except (TypeError, ValueError, LanguageError) as err:
            raise ModelError(f"{name}: bad weights or config: {err}") from err
        lexicon = Lexicon.loads("\n".join(lines), source="model", name=name)
        return cls(lexicon, w, config)

    def to_json_dict(self) -> dict[str, Any]:
        """The model's JSON form (``kejia.parser/1``): lexicon lines, weights, bounds."""
        return {"format": MODEL_FORMAT,
                "lexicon": self.lexicon.dumps().splitlines(),
                "weights": {k: self.weights[k] for k in sorted(self.weights)},
                "config": asdict(self.config)}

    def dumps(self) -> str:
        """The model text (``kejia.parser/1`` JSON, one trailing newline); :meth:`loads`
        reads it back."""
        return json.dumps(self.to_json_dict(), indent=1, ensure_ascii=False) + "\n"

    def with_weights(self, weights: Mapping[str, float]) -> SemanticParser:
        return SemanticParser(self.lexicon, dict(weights), self.config)

    def with_lexicon(self, lexicon: Lexicon) -> SemanticParser:
        return SemanticParser(lexicon, self.weights, self.config)

    def with_names(self, names: Iterable[str]) -> SemanticParser:
        """A parser that also knows the object names or categories ``names`` as nouns.

        Use it with a KB's names (``[o.name for o in kb.objects]``) so that objects the seed
        lexicon lacks can be referred to; known phrases are left as they are.
        """
        extra = []
        for name in names:
            words = tuple(tokenize(name))
            if not words or words in self.lexicon:
                continue
            try:
                pred = predicate_name(" ".join(words))
            except LanguageError:
                continue  # no letter or digit (a lone combining mark): not a noun
            extra.append(LexEntry(words, Primitive("N"), Lambda("x", Pred(pred, (Var("x"),))),
                                  "kb"))
        if not extra:
            return self
        return self.with_lexicon(self.lexicon.with_entries(extra))

    # ------------------------------------------------------------ scoring
    def weight(self, feature: str) -> float:
        w = self.weights.get(feature)
        if w is not None:
            return w
        d = DEFAULT_WEIGHTS.get(feature)
        if d is not None:
            return d
        return DEFAULT_WEIGHTS.get(feature.split(":", 1)[0], 0.0)

    def _score(self, feats: Iterable[str]) -> float:
        return sum(self.weight(f) for f in feats)

    # ------------------------------------------------------------ parsing
    def parse(self, text: str, k: int = 5) -> list[Parse]:
        """The ``k`` best parses of ``text``, best first; empty if nothing parses."""
        return list(self.parse_chart(text, k).parses)

    def parse_chart(self, text: str, k: int = 5, *,
                    allowed_predicates: frozenset[str] | None = None,
                    beam: int | None = None) -> ParseResult:
        """Like :meth:`parse`, with the tokens and the work counters.

        ``allowed_predicates`` keeps only constituents whose LF uses no other predicate
        (constrained parsing for training: LFs only grow, so a constituent with a foreign
        predicate cannot be part of a derivation of the gold LF). ``beam`` overrides the
        configured beam.
        """
        if not isinstance(text, str):
            raise LanguageError(f"the parser reads text, not {type(text).__name__}")
        cfg = self.config
        if beam is not None:
            cfg = ParserConfig(cfg.max_chars, cfg.max_tokens, beam, cfg.composition,
                               cfg.skipping)
        if len(text) > cfg.max_chars:
            raise SentenceTooLongError(
                f"the sentence has {len(text)} characters; the parser reads at most "
                f"{cfg.max_chars} (ParserConfig.max_chars): say it in shorter sentences")
        all_tokens = tokenize(text, limit=cfg.max_chars)
        base_skipped: list[str] = []
        base_feats: list[str] = []
        chart_tokens: list[str] = []
        for tok in all_tokens:
            if self.lexicon.known_word(tok):
                chart_tokens.append(tok)
            else:
                base_skipped.append(tok)
                base_feats.append("skip:unknown")
        if len(chart_tokens) > cfg.max_tokens:
            # never cut silently: a reading of the first words would ground as if complete
            raise SentenceTooLongError(
                f"the sentence has {len(chart_tokens)} words the lexicon knows; the parser "
                f"reads at most {cfg.max_tokens} (ParserConfig.max_tokens, which bounds the "
                "chart's work): say it in shorter sentences")
        truncated = False
        n = len(chart_tokens)
        counters = {"lex": 0, "comb": 0, "items": 0}
        if n == 0:
            stats = ChartStats(len(all_tokens), 0, 0, 0, 0, truncated)
            return ParseResult((), tuple(all_tokens), stats)
        chart = self._fill_chart(chart_tokens, counters, False, cfg, allowed_predicates)
        roots = [it for it in chart[0][n] if _is_root(it.cat)]
        if not roots and cfg.skipping and n > 1:
            # second pass: a constituent may absorb a known word it cannot use
            chart = self._fill_chart(chart_tokens, counters, True, cfg, allowed_predicates)
            roots = [it for it in chart[0][n] if _is_root(it.cat)]
        best: dict[Term, tuple[float, int, str, _Item, str, tuple[str, ...]]] = {}
        base_score = self._score(base_feats)
        for it in roots:
            cat = format_category(it.cat)
            root_feat = f"root:{cat.split('[')[0]}"
            score = it.score + base_score + self.weight(root_feat)
            try:
                lf = canonical(it.sem)
            except LanguageError:
                continue
            prev = best.get(lf)
            if prev is not None and prev[0] >= score:
                continue
            skipped = tuple(_order_skipped(all_tokens, it.skipped, base_skipped))
            best[lf] = (score, len(skipped), format_lf(lf), it, root_feat, skipped)
        ranked = sorted(best.items(), key=lambda kv: (-kv[1][0], kv[1][1], kv[1][2]))
        parses = []
        for lf, (score, _, text, it, root_feat, skipped) in ranked[: max(k, 0)]:
            cat = format_category(it.cat)
            feats = _count((*it.feats, *base_feats, root_feat))
            parses.append(Parse(lf, text, score, cat, act_of(cat), it.derivation(), skipped,
                                feats, content_words(skipped, self.lexicon)))
        stats = ChartStats(len(all_tokens), n, counters["lex"], counters["comb"],
                           counters["items"], truncated)
        return ParseResult(tuple(parses), tuple(all_tokens), stats)

    def _fill_chart(self, tokens: list[str], counters: dict[str, int], skipping: bool,
                    cfg: ParserConfig, allowed: frozenset[str] | None,
                    ) -> list[list[list[_Item]]]:
        n = len(tokens)
        lex = self.lexicon
        maxlen = lex.max_phrase_length
        cells: list[list[dict[tuple[Category, Term], _Item]]] = [
            [{} for _ in range(n + 1)] for _ in range(n + 1)]
        combinators = [COMBINATORS[">"], COMBINATORS["<"]]
        if cfg.composition:
            combinators += [COMBINATORS[">B"], COMBINATORS["<B"]]
        rules = lex.rules

        def add(cell: dict[tuple[Category, Term], _Item], item: _Item) -> None:
            counters["items"] += 1
            if allowed is not None and any(p.name not in allowed for p in predicates(item.sem)):
                return
            old = cell.get(item.key)
            if old is None or item.score > old.score:
                cell[item.key] = item

        # lexical items
        for i in range(n):
            for j in range(i + 1, min(n, i + maxlen) + 1):
                words = tuple(tokens[i:j])
                for entry, extra in lex.lookup(words):
                    counters["lex"] += 1
                    feats = (f"lex:{entry.key}", *extra)
                    add(cells[i][j], _Item(entry.category, alpha_normal(entry.semantics),
                                           self._score(feats), feats, "lex", (), words))
        out: list[list[list[_Item]]] = [[[] for _ in range(n + 1)] for _ in range(n + 1)]
        skip_w = self.weight("skip:known")
        # each combinator's features and their score, without and with "attach:high"
        # (a modifier of an already modified noun: high attachment)
        comb_feats = []
        for comb in combinators:
            plain: tuple[str, ...] = (f"rule:{comb.name}",)
            high = (*plain, "attach:high")
            comb_feats.append((comb, comb.name, plain, self._score(plain), high,
                               self._score(high)))
        rule_feats = [(rule, f"rule:{rule.name}", self.weight(f"rule:{rule.name}"))
                      for rule in rules]
        for length in range(1, n + 1):
            for i in range(0, n - length + 1):
                j = i + length
                cell = cells[i][j]
                for k in range(i + 1, j):
                    left_items = out[i][k]
                    right_items = out[k][j]
                    if not left_items or not right_items:
                        continue
                    counters["comb"] += len(left_items) * len(right_items) * len(comb_feats)
                    for left in left_items:
                        for right in right_items:
                            for comb, name, plain, plain_w, high, high_w in comb_feats:
                                res = comb.combine(left.cat, left.sem, right.cat, right.sem)
                                if res is None:
                                    continue
                                cat, sem = res
                                modifying = name == "<" and _is_modifier(right.cat)
                                rfeats, rw = ((high, high_w) if modifying and left.modified
                                              else (plain, plain_w))
                                made = _Item(cat, alpha_normal(sem),
                                             left.score + right.score + rw,
                                             (*left.feats, *right.feats, *rfeats), name,
                                             (left, right), skipped=left.skipped + right.skipped)
                                made.modified = modifying or (name == ">" and right.modified)
                                add(cell, made)
                if skipping and length > 1:
                    for src, word in ((out[i + 1][j], tokens[i]), (out[i][j - 1], tokens[j - 1])):
                        for it in src:
                            made = _Item(it.cat, it.sem, it.score + skip_w,
                                         (*it.feats, "skip:known"), "skip", (it,), (word,),
                                         (*it.skipped, word))
                            made.modified = it.modified
                            add(cell, made)
                # unary rules, at most two rounds (N => NP, PP => N\N => ...)
                frontier = list(cell.values())
                for _ in range(2):
                    new: list[_Item] = []
                    for it in frontier:
                        for rule, feat, weight in rule_feats:
                            res = rule.apply(it.cat, it.sem)
                            if res is None:
                                continue
                            cand = _Item(res[0], alpha_normal(res[1]), it.score + weight,
                                         (*it.feats, feat), rule.name, (it,),
                                         skipped=it.skipped)
                            cand.modified = it.modified
                            before = cell.get(cand.key)
                            add(cell, cand)
                            if before is None:
                                new.append(cand)
                    frontier = new
                    if not frontier:
                        break
                ranked = sorted(cell.values(), key=_item_order)
                out[i][j] = ranked[: cfg.beam]
        return out


def _item_order(it: _Item) -> tuple[float, int]:
    # ties keep insertion order (sorted is stable; the chart is filled deterministically)
    return (-it.score, len(it.skipped))


def _is_modifier(cat: Category) -> bool:
    """``X\\X`` for a primitive ``X`` (post-nominal modifiers ``N\\N``, ``NP\\NP``)."""
    return (isinstance(cat, Functor) and cat.slash == "\\" and isinstance(cat.arg, Primitive)
            and cat.arg == cat.result)


def _is_root(cat: Category) -> bool:
    return isinstance(cat, Primitive) and cat.name in _ROOTS and not isinstance(cat, Functor)


def _count(feats: Iterable[str]) -> tuple[tuple[str, int], ...]:
    counts: dict[str, int] = {}
    for f in feats:
        counts[f] = counts.get(f, 0) + 1
    return tuple(sorted(counts.items()))


def _order_skipped(tokens: list[str], chart_skipped: tuple[str, ...],
                   base_skipped: list[str]) -> list[str]:
    """Skipped words in sentence order (each occurrence once)."""
    pending: dict[str, int] = {}
    for w in (*chart_skipped, *base_skipped):
        pending[w] = pending.get(w, 0) + 1
    out = []
    for t in tokens:
        if pending.get(t, 0) > 0:
            out.append(t)
            pending[t] -= 1
    return out
