"""Typed lambda-calculus logical forms (LFs): the terms and their walkers.

Terms
-----
``Var(name)``           a variable (entity- or function-typed; bound by a binder, or free);
``Const(name)``         an entity constant (an object id ``3`` or a name ``"ice tea"``);
``Pred(name, args)``    a predicate constant applied to entity arguments: ``drink(x)``,
                        ``left_rel(x, y)``; truth-valued;
``And(conjuncts)``      n-ary conjunction (never nested, never fewer than two conjuncts
                        once built with :func:`conj`);
``Exists(var, body)``   existential quantification over entities;
``Lambda(var, body)``   abstraction; ``App(fn, arg)`` application (``f(y)`` where ``f`` is
                        a bound variable, or ``(lambda x. drink(x))(a)``).

The rest of the logic lives beside this module: :mod:`~pipeline.language.variables`
(free variables, substitution), :mod:`~pipeline.language.reduction` (beta reduction),
:mod:`~pipeline.language.equality` (alpha and canonical equality),
:mod:`~pipeline.language.lf_types` (type inference) and
:mod:`~pipeline.language.lf_text` (the ASCII text form). All are exported by
:mod:`pipeline.language`.

Predicate names follow the grounding conventions of :mod:`pipeline.grounding`: relation
predicates are ``front_rel behind_rel left_rel right_rel above_rel below_rel``; every
other unary predicate names a KB category or an object name normalised by
:func:`predicate_name` (``"ice tea"`` -> ``ice_tea``).
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import TypeAlias

from pipeline.language.errors import LanguageError

__all__ = [
    "And",
    "App",
    "Const",
    "Exists",
    "Lambda",
    "Pred",
    "Term",
    "Var",
    "children",
    "conj",
    "predicate_name",
    "predicates",
]


class _Printed:
    """Terms print in the ASCII syntax of :func:`format_lf`.

    The slots below are per-term memos (not fields: equality, ``repr`` and pickling see
    only the fields): ``_h`` the hash, ``_fv`` the free variables
    (:func:`~pipeline.language.variables.free_vars`), ``_bn`` whether the term is in
    beta-normal form (:func:`~pipeline.language.reduction.beta_reduce` returns it as it
    is), ``_an`` its :func:`~pipeline.language.equality.alpha_normal` form (``None``
    when that is the term itself) and ``_dl`` its texts of
    :func:`~pipeline.language.display.display_lf` by category (a lexical entry's
    semantics is displayed in every derivation that uses the entry). A term is
    immutable, so each is computed at most
    once, on first use, and set with ``object.__setattr__``; an unset memo is read with
    ``getattr(term, name, default)``. They live as long as the term and are functions of
    it: nothing is shared between parsers or calls.
    """

    __slots__ = ("_an", "_bn", "_dl", "_fv", "_h")
    _an: Term | None
    _bn: bool
    _dl: dict[object, str]
    _fv: frozenset[str]
    _h: int

    def _memo_hash(self) -> int:
        """The dataclass's hash (of the tuple of the fields), memoised in ``_h``; each
        term class sets ``__hash__`` to it in its body (so that ``dataclass`` keeps it)."""
        h: int | None = getattr(self, "_h", None)
        if h is None:
            h = hash(tuple([getattr(self, f) for f in self.__match_args__]))  # type: ignore[attr-defined]
            object.__setattr__(self, "_h", h)
        return h

    def __str__(self) -> str:
        from pipeline.language.lf_text import format_lf  # the text form builds on the terms

        return format_lf(self)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class Var(_Printed):
    name: str

    __hash__ = _Printed._memo_hash


@dataclass(frozen=True, slots=True)
class Const(_Printed):
    name: str

    __hash__ = _Printed._memo_hash


@dataclass(frozen=True, slots=True)
class Pred(_Printed):
    name: str
    args: tuple[Term, ...]

    __hash__ = _Printed._memo_hash


@dataclass(frozen=True, slots=True)
class And(_Printed):
    conjuncts: tuple[Term, ...]

    __hash__ = _Printed._memo_hash


@dataclass(frozen=True, slots=True)
class Exists(_Printed):
    var: str
    body: Term

    __hash__ = _Printed._memo_hash


@dataclass(frozen=True, slots=True)
class Lambda(_Printed):
    var: str
    body: Term

    __hash__ = _Printed._memo_hash


@dataclass(frozen=True, slots=True)
class App(_Printed):
    fn: Term
    arg: Term

    __hash__ = _Printed._memo_hash


Term: TypeAlias = Var | Const | Pred | And | Exists | Lambda | App


def conj(parts: Iterable[Term]) -> Term:
    """The conjunction of ``parts``, flattened; a single part is returned as it is."""
    flat: list[Term] = []
    for p in parts:
        if isinstance(p, And):
            flat.extend(p.conjuncts)
        else:
            flat.append(p)
    if not flat:
        raise LanguageError("a conjunction needs at least one conjunct")
    return flat[0] if len(flat) == 1 else And(tuple(flat))


def predicate_name(text: str) -> str:
    """A KB category or object name as a predicate: ``"Ice Tea"`` -> ``ice_tea``.

    Predicate names are ASCII (the text form's identifiers): accents are dropped
    (``"Café"`` -> ``cafe``) and any other letter or digit is written as its code point
    (``"牛奶"`` -> ``u725b_u5976``), so that every name with a letter or digit in any
    script has a predicate.
    """
    folded = unicodedata.normalize("NFKD", text.strip().lower())
    parts: list[str] = []
    for ch in folded:
        if ch.isascii():
            parts.append(ch if ch.isalnum() else " ")
        elif unicodedata.category(ch).startswith("M"):
            continue  # a combining mark (the accent of a decomposed letter)
        elif ch.isalnum():
            parts.append(f" u{ord(ch):04x} ")
        else:
            parts.append(" ")
    name = "_".join("".join(parts).split())
    name = re.sub(r"[^0-9a-z]+", "_", name).strip("_")
    if not name:
        raise LanguageError(f"{text!r} cannot be a predicate name (no letters or digits)")
    if name[0].isdigit():
        name = "n" + name
    return name



def children(term: Term) -> tuple[Term, ...]:
    """The immediate subterms of ``term``, left to right (binders: their body)."""
    if isinstance(term, Pred):
        return term.args
    if isinstance(term, And):
        return term.conjuncts
    if isinstance(term, App):
        return (term.fn, term.arg)
    if isinstance(term, Exists | Lambda):
        return (term.body,)
    return ()



def predicates(term: Term) -> Iterator[Pred]:
    """Every predicate application in ``term`` (pre-order)."""
    if isinstance(term, Pred):
        yield term
        for a in term.args:
            yield from predicates(a)
    elif isinstance(term, And):
        for c in term.conjuncts:
            yield from predicates(c)
    elif isinstance(term, Exists | Lambda):
        yield from predicates(term.body)
    elif isinstance(term, App):
        yield from predicates(term.fn)
        yield from predicates(term.arg)
