"""Variables of logical forms: free variables, fresh names, capture-avoiding substitution.

The free variables of a term are computed once per term and kept on it (the ``_fv``
memo of :class:`~pipeline.language.terms.Var` and the other terms): terms are immutable.
"""

from __future__ import annotations

from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var

__all__ = ["all_names", "free_vars", "fresh_name", "substitute"]

_NONE: frozenset[str] = frozenset()


def free_vars(term: Term) -> frozenset[str]:
    """The names of the variables of ``term`` not bound by a binder inside it."""
    fv: frozenset[str] | None = getattr(term, "_fv", None)
    if fv is not None:
        return fv
    if isinstance(term, Var):
        fv = frozenset((term.name,))
    elif isinstance(term, Const):
        fv = _NONE
    elif isinstance(term, Pred | And):
        parts = term.args if isinstance(term, Pred) else term.conjuncts
        fv = _NONE
        for a in parts:
            sub = free_vars(a)
            if sub:
                fv = sub if not fv else fv | sub
    elif isinstance(term, Exists | Lambda):
        fv = free_vars(term.body)
        if term.var in fv:
            fv = fv - {term.var}
    else:
        fv = free_vars(term.fn)
        sub = free_vars(term.arg)
        if sub:
            fv = sub if not fv else fv | sub
    object.__setattr__(term, "_fv", fv)
    return fv


def all_names(term: Term, out: set[str]) -> None:
    """Add every variable name of ``term``, bound or free, to ``out``."""
    if isinstance(term, Var):
        out.add(term.name)
    elif isinstance(term, Pred):
        for a in term.args:
            all_names(a, out)
    elif isinstance(term, And):
        for c in term.conjuncts:
            all_names(c, out)
    elif isinstance(term, Exists | Lambda):
        out.add(term.var)
        all_names(term.body, out)
    elif isinstance(term, App):
        all_names(term.fn, out)
        all_names(term.arg, out)


def fresh_name(base: str, avoid: set[str] | frozenset[str]) -> str:
    """``base`` with a number (``y`` -> ``y1``, ``y2``, ...) that is not in ``avoid``."""
    stem = base.rstrip("0123456789") or "v"
    i = 1
    while f"{stem}{i}" in avoid:
        i += 1
    return f"{stem}{i}"


def substitute(term: Term, name: str, value: Term) -> Term:
    """``term`` with the free occurrences of variable ``name`` replaced by ``value``.

    Capture-avoiding: a binder whose variable is free in ``value`` is renamed. Subterms
    in which ``name`` is not free are kept as they are (the same objects).
    """
    fv = free_vars(value)
    return _subst(term, name, value, fv)


def _subst(term: Term, name: str, value: Term, fv: frozenset[str]) -> Term:
    if name not in free_vars(term):
        return term  # nothing to replace (and so no binder to rename) below
    if isinstance(term, Var):
        return value  # free and named ``name``
    if isinstance(term, Pred):
        return Pred(term.name, tuple([_subst(a, name, value, fv) for a in term.args]))
    if isinstance(term, And):
        return And(tuple([_subst(c, name, value, fv) for c in term.conjuncts]))
    if isinstance(term, App):
        return App(_subst(term.fn, name, value, fv), _subst(term.arg, name, value, fv))
    assert isinstance(term, Exists | Lambda)  # Const has no free variable
    # a binder of another variable (``name`` is free in the body)
    var, body = term.var, term.body
    if var in fv:
        avoid: set[str] = set(fv)
        all_names(body, avoid)
        avoid.add(name)
        new = fresh_name(var, avoid)
        body = _subst(body, var, Var(new), frozenset((new,)))
        var = new
    body = _subst(body, name, value, fv)
    return Lambda(var, body) if isinstance(term, Lambda) else Exists(var, body)
