"""Beta reduction of logical forms, bounded so that it always terminates.

A term already in beta-normal form (no redex, conjunctions flat) is returned as it is:
whether a term is normal is computed once per term and kept on it (the ``_bn`` memo of
the terms), and every result of :func:`beta_reduce` is marked normal. Reducing the
application of two normal terms (the chart's ``f(a)``) thus walks only the parts that
the substitution changed.
"""

from __future__ import annotations

from pipeline.language.errors import LanguageError
from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var, conj
from pipeline.language.variables import free_vars, substitute

__all__ = ["beta_reduce"]

_MAX_REDUCTION_STEPS = 2_000


def beta_reduce(term: Term) -> Term:
    """The beta-normal form of ``term`` (conjunctions flattened on the way).

    Raises :class:`LanguageError` when reduction does not terminate within a bound
    (self-application such as ``(lambda x. x(x))(lambda x. x(x))``).
    """
    budget = [_MAX_REDUCTION_STEPS]
    try:
        out = _beta(term, budget)
    except RecursionError as err:
        raise LanguageError("beta reduction does not terminate (too deep)") from err
    object.__setattr__(out, "_bn", True)
    if not free_vars(term):  # reduction never adds a free variable
        object.__setattr__(out, "_fv", free_vars(term))
    return out


def _normal(term: Term) -> bool:
    """Whether ``_beta`` would give ``term`` back unchanged: no redex, every conjunction
    of two or more conjuncts none of which is a conjunction."""
    ok: bool | None = getattr(term, "_bn", None)
    if ok is not None:
        return ok
    if isinstance(term, Var | Const):
        ok = True
    elif isinstance(term, Pred):
        ok = True
        for a in term.args:
            if not _normal(a):
                ok = False
                break
    elif isinstance(term, And):
        ok = len(term.conjuncts) > 1
        for c in term.conjuncts:
            if isinstance(c, And) or not _normal(c):
                ok = False
                break
    elif isinstance(term, Lambda | Exists):
        ok = _normal(term.body)
    else:
        ok = not isinstance(term.fn, Lambda) and _normal(term.fn) and _normal(term.arg)
    object.__setattr__(term, "_bn", ok)
    return ok


def _beta(term: Term, budget: list[int]) -> Term:
    if _normal(term):
        return term
    if isinstance(term, Pred):
        return Pred(term.name, tuple([_beta(a, budget) for a in term.args]))
    if isinstance(term, And):
        return conj([_beta(c, budget) for c in term.conjuncts])
    if isinstance(term, Lambda):
        return Lambda(term.var, _beta(term.body, budget))
    if isinstance(term, Exists):
        return Exists(term.var, _beta(term.body, budget))
    assert isinstance(term, App)  # a variable or a constant is normal
    fn = _beta(term.fn, budget)
    arg = _beta(term.arg, budget)
    if isinstance(fn, Lambda):
        budget[0] -= 1
        if budget[0] < 0:
            raise LanguageError("beta reduction does not terminate (step bound exceeded)")
        return _beta(substitute(fn.body, fn.var, arg), budget)
    return App(fn, arg)
