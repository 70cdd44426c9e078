"""Logical forms for people: readable variable names in derivations and parse output."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

from pipeline.language.ccg import Category, Functor
from pipeline.language.equality import alpha_normal
from pipeline.language.errors import LanguageError
from pipeline.language.lf_text import format_lf
from pipeline.language.lf_types import FnType, binder_types
from pipeline.language.terms import Lambda, Term
from pipeline.language.variables import free_vars

__all__ = ["display_lf"]


def _names(first: tuple[str, ...], stem: str) -> Iterator[str]:
    yield from first
    yield from (f"{stem}{i}" for i in itertools.count(len(first)))


def display_lf(term: Term, category: Category | None = None) -> str:
    """The text of ``term`` with readable variable names: ``lambda f. lambda x. f(x)``.

    Function-valued variables are named f, g, h, ...; entity variables x, y, z, ...
    (by order of binding). With the ``category`` of the term, the leading lambdas that
    take the category's arguments count as functions (every category denotes a set).
    The term is alpha-equivalent to the input.
    """
    memo: dict[object, str] | None = getattr(term, "_dl", None)
    if memo is not None:
        done = memo.get(category)
        if done is not None:
            return done
    else:
        memo = {}
        object.__setattr__(term, "_dl", memo)
    text = _display(term, category)
    if len(memo) < _MEMO_CATEGORIES:
        memo[category] = text
    return text


_MEMO_CATEGORIES = 4  # texts kept per term (a term is usually shown with one category)


def _display(term: Term, category: Category | None) -> str:
    ent_names = _names(("x", "y", "z", "w", "v", "u"), "x")
    fn_names = _names(("f", "g", "h", "p", "q", "r"), "f")
    placeholder = alpha_normal(term)  # distinct binder names
    try:
        types = binder_types(placeholder)
    except LanguageError:
        return format_lf(term)
    head: Term = placeholder
    cat = category
    while isinstance(cat, Functor) and isinstance(head, Lambda):
        types[head.var] = FnType("e", "t")
        head, cat = head.body, cat.result
    # the binders of ``placeholder`` have distinct names and ``types`` lists them in
    # pre-order (the order type inference meets them)
    mapping = {v: next(fn_names) if isinstance(ty, FnType) else next(ent_names)
               for v, ty in types.items()}
    if len(set(mapping.values())) != len(mapping) or set(mapping.values()) & free_vars(term):
        return format_lf(term)
    return format_lf(placeholder, names=mapping)
