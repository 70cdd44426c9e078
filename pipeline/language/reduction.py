"""Beta reduction of logical forms, bounded so that it always terminates."""

from __future__ import annotations

from pipeline.language.errors import LanguageError
from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var, conj
from pipeline.language.variables import substitute

__all__ = ["beta_reduce"]

_MAX_REDUCTION_STEPS = 2_000


def beta_reduce(term: Term) -> Term:
    """The beta-normal form of ``term`` (conjunctions flattened on the way).

    Raises :class:`LanguageError` when reduction does not terminate within a bound
    (self-application such as ``(lambda x. x(x))(lambda x. x(x))``).
    """
    budget = [_MAX_REDUCTION_STEPS]
    try:
        return _beta(term, budget)
    except RecursionError as err:
        raise LanguageError("beta reduction does not terminate (too deep)") from err


def _beta(term: Term, budget: list[int]) -> Term:
    if isinstance(term, Var | Const):
        return term
    if isinstance(term, Pred):
        return Pred(term.name, tuple(_beta(a, budget) for a in term.args))
    if isinstance(term, And):
        return conj(_beta(c, budget) for c in term.conjuncts)
    if isinstance(term, Lambda):
        return Lambda(term.var, _beta(term.body, budget))
    if isinstance(term, Exists):
        return Exists(term.var, _beta(term.body, budget))
    fn = _beta(term.fn, budget)
    arg = _beta(term.arg, budget)
    if isinstance(fn, Lambda):
        budget[0] -= 1
        if budget[0] < 0:
            raise LanguageError("beta reduction does not terminate (step bound exceeded)")
        return _beta(substitute(fn.body, fn.var, arg), budget)
    return App(fn, arg)
