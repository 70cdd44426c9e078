"""CCG categories and combinators.

Categories are primitive (``N``, ``NP``, ``PP``, ``S``, optionally with a feature:
``S[dcl]`` declarative, ``S[req]`` request, ``S[q]`` question) or slashed: ``X/Y`` looks
for a ``Y`` on its right, ``X\\Y`` for a ``Y`` on its left. Slashes associate to the left
(``S/NP/N`` is ``(S/NP)/N``). A primitive without a feature matches the same primitive
with any feature (``S/S`` applies to ``S[req]``); the features of a result are kept.

Combinators (``NAME: left right => result``, semantics in the lambda calculus):

========  =====================================  ==========================
``>``     ``X/Y : f``   ``Y : a``                ``X : f(a)``
``<``     ``Y : a``     ``X\\Y : f``             ``X : f(a)``
``>B``    ``X/Y : f``   ``Y/Z : g``              ``X/Z : lambda z. f(g(z))``
``<B``    ``Y\\Z : g``  ``X\\Y : f``             ``X\\Z : lambda z. f(g(z))``
========  =====================================  ==========================

Unary rules (type raising ``>T``: ``NP : a => S/(S\\NP) : lambda f. f(a)``, and the
grammar's type-changing rules such as ``N => NP`` for bare nouns or ``PP => N\\N`` for
post-nominal modifiers) are :class:`UnaryRule` values. Binary combinators follow the
:class:`Combinator` protocol and are looked up by name in :data:`COMBINATORS`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Protocol, TypeAlias

from pipeline.language.errors import LanguageError
from pipeline.language.reduction import beta_reduce
from pipeline.language.terms import App, Lambda, Term, Var
from pipeline.language.variables import free_vars

__all__ = [
    "COMBINATORS",
    "BackwardApplication",
    "BackwardComposition",
    "Category",
    "Combinator",
    "ForwardApplication",
    "ForwardComposition",
    "Functor",
    "Primitive",
    "UnaryRule",
    "format_category",
    "parse_category",
    "type_raise",
    "unify",
]


class _Memo:
    """Per-category memos (slots, not fields: equality, ``repr`` and pickling see only
    the fields): ``_h`` the hash, ``_s`` the text of :func:`format_category`. A category
    is immutable; each memo is set once, on first use, with ``object.__setattr__``."""

    __slots__ = ("_h", "_s")
    _h: int
    _s: str


@dataclass(frozen=True, slots=True)
class Primitive(_Memo):
    name: str
    feature: str | None = None

    def __str__(self) -> str:
        return self.name if self.feature is None else f"{self.name}[{self.feature}]"

    def __hash__(self) -> int:  # the dataclass's hash, memoised
        h: int | None = getattr(self, "_h", None)
        if h is None:
            h = hash((self.name, self.feature))
            object.__setattr__(self, "_h", h)
        return h


@dataclass(frozen=True, slots=True)
class Functor(_Memo):
    result: Category
    slash: str  # "/" (argument on the right) or "\\" (on the left)
    arg: Category

    def __str__(self) -> str:
        return format_category(self)

    def __hash__(self) -> int:  # the dataclass's hash, memoised
        h: int | None = getattr(self, "_h", None)
        if h is None:
            h = hash((self.result, self.slash, self.arg))
            object.__setattr__(self, "_h", h)
        return h


Category: TypeAlias = Primitive | Functor


def format_category(cat: Category) -> str:
    done: str | None = getattr(cat, "_s", None)
    if done is not None:
        return done
    if isinstance(cat, Primitive):
        text = str(cat)
    else:
        left = format_category(cat.result)
        right = format_category(cat.arg)
        if isinstance(cat.result, Functor):
            left = f"({left})"
        if isinstance(cat.arg, Functor):
            right = f"({right})"
        text = f"{left}{cat.slash}{right}"
    object.__setattr__(cat, "_s", text)
    return text


_CAT_TOKEN = re.compile(r"\s*(?:([A-Za-z]+)(?:\[([A-Za-z0-9_]+)\])?|([/\\()]))")


def parse_category(text: str) -> Category:
    """Read ``(S[dcl]\\NP)/PP`` and the like. Raises :class:`LanguageError`."""
    tokens: list[str] = []
    pos = 0
    text_s = text.strip()
    while pos < len(text_s):
        m = _CAT_TOKEN.match(text_s, pos)
        if m is None or m.end() == pos:
            raise LanguageError(f"category {text!r}: unexpected character at {pos}")
        if m.group(1):
            tokens.append(m.group(1) + (f"[{m.group(2)}]" if m.group(2) else ""))
        else:
            tokens.append(m.group(3))
        pos = m.end()
    if not tokens:
        raise LanguageError("category is empty")
    i = 0

    def atom() -> Category:
        nonlocal i
        if i >= len(tokens):
            raise LanguageError(f"category {text!r}: unexpected end")
        tok = tokens[i]
        i += 1
        if tok == "(":
            cat = expr()
            if i >= len(tokens) or tokens[i] != ")":
                raise LanguageError(f"category {text!r}: missing ')'")
            i += 1
            return cat
        if tok in ("/", "\\", ")"):
            raise LanguageError(f"category {text!r}: unexpected {tok!r}")
        m = re.fullmatch(r"([A-Za-z]+)(?:\[([A-Za-z0-9_]+)\])?", tok)
        assert m is not None
        return Primitive(m.group(1), m.group(2))

    def expr() -> Category:
        nonlocal i
        cat = atom()
        while i < len(tokens) and tokens[i] in ("/", "\\"):
            slash = tokens[i]
            i += 1
            cat = Functor(cat, slash, atom())
        return cat

    cat = expr()
    if i != len(tokens):
        raise LanguageError(f"category {text!r}: unexpected {tokens[i]!r}")
    return cat


def unify(pattern: Category, actual: Category) -> bool:
    """Whether ``actual`` fills a slot of category ``pattern`` (features may be unspecified)."""
    if pattern is actual:
        return True
    if isinstance(pattern, Primitive):
        if not isinstance(actual, Primitive) or pattern.name != actual.name:
            return False
        return pattern.feature is None or actual.feature is None or (
            pattern.feature == actual.feature)
    if not isinstance(actual, Functor) or pattern.slash != actual.slash:
        return False
    return unify(pattern.result, actual.result) and unify(pattern.arg, actual.arg)


def _fresh_var(avoid: frozenset[str]) -> str:
    for name in ("z", "w", "v", "u"):
        if name not in avoid:
            return name
    i = 1
    while f"z{i}" in avoid:
        i += 1
    return f"z{i}"


class Combinator(Protocol):
    """A binary combinatory rule."""

    @property
    def name(self) -> str: ...

    def combine(self, left: Category, lsem: Term, right: Category, rsem: Term
                ) -> tuple[Category, Term] | None: ...


@dataclass(frozen=True, slots=True)
class ForwardApplication:
    name: str = ">"

    def combine(self, left: Category, lsem: Term, right: Category, rsem: Term
                ) -> tuple[Category, Term] | None:
        if isinstance(left, Functor) and left.slash == "/" and unify(left.arg, right):
            return left.result, beta_reduce(App(lsem, rsem))
        return None


@dataclass(frozen=True, slots=True)
class BackwardApplication:
    name: str = "<"

    def combine(self, left: Category, lsem: Term, right: Category, rsem: Term
                ) -> tuple[Category, Term] | None:
        if isinstance(right, Functor) and right.slash == "\\" and unify(right.arg, left):
            return right.result, beta_reduce(App(rsem, lsem))
        return None


def _compose(f: Term, g: Term) -> Term:
    z = _fresh_var(free_vars(f) | free_vars(g))
    return beta_reduce(Lambda(z, App(f, App(g, Var(z)))))


@dataclass(frozen=True, slots=True)
class ForwardComposition:
    name: str = ">B"

    def combine(self, left: Category, lsem: Term, right: Category, rsem: Term
                ) -> tuple[Category, Term] | None:
        if (isinstance(left, Functor) and left.slash == "/" and isinstance(right, Functor)
                and right.slash == "/" and unify(left.arg, right.result)):
            return Functor(left.result, "/", right.arg), _compose(lsem, rsem)
        return None


@dataclass(frozen=True, slots=True)
class BackwardComposition:
    name: str = "<B"

    def combine(self, left: Category, lsem: Term, right: Category, rsem: Term
                ) -> tuple[Category, Term] | None:
        if (isinstance(left, Functor) and left.slash == "\\" and isinstance(right, Functor)
                and right.slash == "\\" and unify(right.arg, left.result)):
            return Functor(right.result, "\\", left.arg), _compose(rsem, lsem)
        return None


COMBINATORS: dict[str, Combinator] = {
    c.name: c for c in (ForwardApplication(), BackwardApplication(),
                        ForwardComposition(), BackwardComposition())
}


@dataclass(frozen=True, slots=True)
class UnaryRule:
    """``source => target : semantics(a)``: a type-changing rule of the grammar.

    ``semantics`` is a lambda term applied to the constituent's semantics.
    """

    name: str
    source: Category
    target: Category
    semantics: Term

    def apply(self, cat: Category, sem: Term) -> tuple[Category, Term] | None:
        if unify(self.source, cat):
            return self.target, beta_reduce(App(self.semantics, sem))
        return None


def type_raise(source: Category, result: Category, forward: bool = True) -> UnaryRule:
    """Type raising ``X => T/(T\\X)`` (forward, ``>T``) or ``X => T\\(T/X)`` (``<T``)."""
    inner = Functor(result, "\\" if forward else "/", source)
    target = Functor(result, "/" if forward else "\\", inner)
    sem = Lambda("a", Lambda("f", App(Var("f"), Var("a"))))
    return UnaryRule(">T" if forward else "<T", source, target, sem)
