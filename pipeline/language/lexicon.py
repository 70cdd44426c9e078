"""The CCG lexicon: entries ``words := category : semantics`` and the grammar's unary rules.

Lexicon file format (``*.ccg``, UTF-8, one item a line)
-------------------------------------------------------
::

    # a comment; blank lines are ignored
    drink | drinks          := N : lambda x. drink(x)
    to the left of | left of := PP/NP : lambda g. lambda x. exists y. left_rel(x, y) & g(y)
    rule bare_noun: N => NP : lambda f. f

- an entry is ``PHRASES := CATEGORY : LF``; ``PHRASES`` is one or more phrases separated
  by ``|``, each one or more lowercase words (multi-word entries such as
  ``in front of`` or ``ice tea`` match consecutive tokens); every phrase gets the same
  category and semantics;
- ``CATEGORY`` is read by :func:`pipeline.language.ccg.parse_category`, ``LF`` by
  :func:`pipeline.language.lf_text.parse_lf` (see ``docs/language.md``);
- ``rule NAME: SOURCE => TARGET : LF`` declares a unary type-changing rule; ``LF`` is
  applied to the constituent's semantics;
- words are matched after :func:`~pipeline.language.tokens.tokenize` (lowercase,
  contractions expanded, punctuation dropped);
- the semantics of an entry has no free variable.

A lexicon is text in and text out (:meth:`Lexicon.loads`, :meth:`Lexicon.dumps`): reading
and writing files is the caller's business. The seed lexicon is the package's own data.

An unknown word that ends like an English plural (``-s``, ``-es``, ``-ies``) is looked up
by its singular when the singular has a noun (``N``) entry; such a match carries the
feature ``morph:plural``.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from importlib import resources

from pipeline.language.ccg import (
    Category,
    Primitive,
    UnaryRule,
    format_category,
    parse_category,
)
from pipeline.language.errors import LanguageError, LexiconError
from pipeline.language.lf_text import format_lf, parse_lf
from pipeline.language.lf_types import type_of
from pipeline.language.terms import Term, predicates
from pipeline.language.tokens import tokenize
from pipeline.language.variables import free_vars

__all__ = [
    "LexEntry",
    "Lexicon",
    "format_entry",
    "parse_entry",
    "seed_lexicon",
    "seed_lexicon_text",
]


class _KeyMemo:
    """The memo of :attr:`LexEntry.key` (a slot, not a field: equality, ``repr`` and
    pickling see only the fields); set once, on first use."""

    __slots__ = ("_key",)
    _key: str


@dataclass(frozen=True, slots=True)
class LexEntry(_KeyMemo):
    """``words := category : semantics``; ``source`` tells where it came from."""

    words: tuple[str, ...]
    category: Category
    semantics: Term
    source: str = "seed"

    @property
    def key(self) -> str:
        """A stable identifier (the entry's text line), used as a feature name."""
        key: str | None = getattr(self, "_key", None)
        if key is None:
            key = format_entry(self)
            object.__setattr__(self, "_key", key)
        return key


def format_entry(entry: LexEntry) -> str:
    return (f"{' '.join(entry.words)} := {format_category(entry.category)} : "
            f"{format_lf(entry.semantics)}")


_ENTRY_LINE = re.compile(r"^(?P<words>[^:=]+?)\s*:=\s*(?P<cat>[^:]+?)\s*:\s*(?P<lf>.+)$")
_RULE_LINE = re.compile(
    r"^rule\s+(?P<name>[A-Za-z0-9_\-]+)\s*:\s*(?P<src>[^=]+?)\s*=>\s*(?P<tgt>[^:]+?)"
    r"\s*:\s*(?P<lf>.+)$")


def _check_semantics(sem: Term, where: str) -> None:
    free = free_vars(sem)
    if free:
        raise LexiconError(f"{where}: the semantics {format_lf(sem)} has free variable(s) "
                           f"{', '.join(sorted(free))} (bind them with lambda or exists; "
                           f"write an object name as a quoted constant)")
    try:
        type_of(sem)
    except LanguageError as err:
        raise LexiconError(f"{where}: {err}") from err


def parse_entry(line: str, source: str = "seed", where: str = "entry") -> list[LexEntry]:
    """The entries of one ``PHRASES := CATEGORY : LF`` line."""
    m = _ENTRY_LINE.match(line.strip())
    if m is None:
        raise LexiconError(f"{where}: expected 'words := CATEGORY : LF', got {line.strip()!r}")
    try:
        cat = parse_category(m.group("cat"))
        sem = parse_lf(m.group("lf"))
    except LanguageError as err:
        raise LexiconError(f"{where}: {err}") from err
    _check_semantics(sem, where)
    entries = []
    for phrase in m.group("words").split("|"):
        words = tuple(tokenize(phrase))
        if not words:
            raise LexiconError(f"{where}: empty phrase in {m.group('words')!r}")
        entries.append(LexEntry(words, cat, sem, source))
    return entries


def _parse_rule(line: str, where: str) -> UnaryRule:
    m = _RULE_LINE.match(line.strip())
    if m is None:
        raise LexiconError(f"{where}: expected 'rule NAME: SOURCE => TARGET : LF'")
    try:
        return UnaryRule(m.group("name"), parse_category(m.group("src")),
                         parse_category(m.group("tgt")), parse_lf(m.group("lf")))
    except LanguageError as err:
        raise LexiconError(f"{where}: {err}") from err


def _format_rule(rule: UnaryRule) -> str:
    return (f"rule {rule.name}: {format_category(rule.source)} => "
            f"{format_category(rule.target)} : {format_lf(rule.semantics)}")


@dataclass(frozen=True, slots=True)
class Lexicon:
    """Entries indexed by their word tuples, and the unary rules of the grammar."""

    entries: tuple[LexEntry, ...]
    rules: tuple[UnaryRule, ...] = ()
    _index: dict[tuple[str, ...], tuple[LexEntry, ...]] = field(
        default_factory=dict, compare=False, repr=False)
    _max_len: list[int] = field(default_factory=lambda: [1], compare=False, repr=False)
    _vocab: set[str] = field(default_factory=set, compare=False, repr=False)
    _content: set[str] = field(default_factory=set, compare=False, repr=False)
    _text: list[str] = field(default_factory=list, compare=False, repr=False)  # dumps, once

    def __post_init__(self) -> None:
        index: dict[tuple[str, ...], list[LexEntry]] = {}
        seen: set[tuple[tuple[str, ...], str]] = set()
        for e in self.entries:
            k = (e.words, e.key)
            if k in seen:
                continue
            seen.add(k)
            index.setdefault(e.words, []).append(e)
        self._index.update({k: tuple(v) for k, v in index.items()})
        self._max_len[0] = max((len(k) for k in index), default=1)
        self._vocab.update(w for k in index for w in k)
        self._content.update(w for k, es in index.items() for w in k
                             if any(_has_content(e.semantics) for e in es))

    # ----------------------------------------------------------- building
    @classmethod
    def loads(cls, text: str, source: str = "seed", name: str = "lexicon") -> Lexicon:
        """The lexicon of a ``*.ccg`` text; errors name ``name`` and the line."""
        entries: list[LexEntry] = []
        rules: list[UnaryRule] = []
        for lineno, raw in enumerate(text.splitlines(), 1):
            line = raw.split("#", 1)[0].strip() if not raw.lstrip().startswith("#") else ""
            if not line:
                continue
            where = f"{name}:{lineno}"
            if line.startswith("rule ") and "=>" in line:
                rules.append(_parse_rule(line, where))
            else:
                entries.extend(parse_entry(line, source, where))
        return cls(tuple(entries), tuple(rules))

    def dumps(self) -> str:
        """The ``*.ccg`` text of the lexicon (rules first); :meth:`loads` reads it back."""
        if not self._text:
            lines = [_format_rule(r) for r in self.rules]
            lines += [format_entry(e) for e in self.unique_entries()]
            self._text.append("\n".join(lines) + "\n")
        return self._text[0]

    def unique_entries(self) -> Iterator[LexEntry]:
        for entries in self._index.values():
            yield from entries

    def with_entries(self, extra: Iterable[LexEntry]) -> Lexicon:
        return Lexicon(self.entries + tuple(extra), self.rules)

    def without(self, keys: Iterable[str]) -> Lexicon:
        drop = set(keys)
        return Lexicon(tuple(e for e in self.entries if e.key not in drop), self.rules)

    # ----------------------------------------------------------- lookup
    @property
    def max_phrase_length(self) -> int:
        return self._max_len[0]

    def __len__(self) -> int:
        return sum(len(v) for v in self._index.values())

    def __contains__(self, words: object) -> bool:
        return words in self._index

    def lookup(self, words: tuple[str, ...]) -> tuple[tuple[LexEntry, tuple[str, ...]], ...]:
        """Entries for ``words`` with the extra features of the match (``morph:plural``)."""
        found = self._index.get(words)
        if found:
            return tuple((e, ()) for e in found)
        if len(words) == 0:
            return ()
        last = words[-1]
        out: list[tuple[LexEntry, tuple[str, ...]]] = []
        for stem in _singulars(last):
            for e in self._index.get((*words[:-1], stem), ()):
                if isinstance(e.category, Primitive) and e.category.name == "N":
                    out.append((e, ("morph:plural",)))
            if out:
                break
        return tuple(out)

    def known_word(self, word: str) -> bool:
        """Whether ``word`` occurs in some entry (for the unknown-word penalty)."""
        return word in self._vocab or any(w in self._vocab for w in _singulars(word))

    def content_word(self, word: str) -> bool:
        """Whether some entry containing ``word`` (or its singular) means something: its
        semantics has a predicate other than the generic ``object`` (see
        :mod:`pipeline.language.content`)."""
        return word in self._content or any(w in self._content for w in _singulars(word))

    def categories_of(self, words: tuple[str, ...]) -> tuple[Category, ...]:
        return tuple(e.category for e, _ in self.lookup(words))


_GENERIC = frozenset({"object", "thing", "entity"})


def _has_content(sem: Term) -> bool:
    return any(p.name not in _GENERIC for p in predicates(sem))


def _singulars(word: str) -> list[str]:
    out = []
    if len(word) > 3 and word.endswith("ies"):
        out.append(word[:-3] + "y")
    if len(word) > 3 and word.endswith("es"):
        out.append(word[:-2])
    if len(word) > 2 and word.endswith("s") and not word.endswith("ss"):
        out.append(word[:-1])
    return out


def seed_lexicon_text() -> str:
    """The text of the seed lexicon shipped in the package (``lexicon/seed.ccg``)."""
    return resources.files("pipeline.language").joinpath("lexicon/seed.ccg").read_text(
        encoding="utf-8")


def seed_lexicon() -> Lexicon:
    """The seed lexicon: the paper's vocabulary and the simulated object set (parsed once
    per process for each text of ``seed.ccg``; a :class:`Lexicon` is immutable)."""
    return _seed_from_text(seed_lexicon_text())


@functools.lru_cache(maxsize=2)
def _seed_from_text(text: str) -> Lexicon:
    return Lexicon.loads(text, source="seed", name="seed.ccg")
