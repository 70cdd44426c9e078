"""The per-term memos (hash, free variables, beta-normality, alpha-normal form, display
text) change no result: the memoised functions equal their plain definitions (written
here as oracles), and memos are invisible to equality, ``repr`` and pickling."""

from __future__ import annotations

import contextlib
import pickle

from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.language import (
    And,
    App,
    Const,
    Exists,
    Lambda,
    Pred,
    Term,
    Var,
    alpha_normal,
    beta_reduce,
    canonical,
    display_lf,
    format_lf,
    free_vars,
    parse_lf,
    substitute,
)
from pipeline.language.errors import LanguageError
from pipeline.language.variables import all_names, fresh_name

# ------------------------------------------------------------------ oracles
# the straightforward definitions (no memo, no sharing), as they were before the memos


def _fv(t: Term) -> frozenset[str]:
    if isinstance(t, Var):
        return frozenset((t.name,))
    if isinstance(t, Const):
        return frozenset()
    if isinstance(t, Pred):
        return frozenset().union(*(_fv(a) for a in t.args))
    if isinstance(t, And):
        return frozenset().union(*(_fv(c) for c in t.conjuncts))
    if isinstance(t, Exists | Lambda):
        return _fv(t.body) - {t.var}
    return _fv(t.fn) | _fv(t.arg)


def _subst(t: Term, name: str, value: Term, fv: frozenset[str]) -> Term:
    if isinstance(t, Var):
        return value if t.name == name else t
    if isinstance(t, Const):
        return t
    if isinstance(t, Pred):
        return Pred(t.name, tuple(_subst(a, name, value, fv) for a in t.args))
    if isinstance(t, And):
        return And(tuple(_subst(c, name, value, fv) for c in t.conjuncts))
    if isinstance(t, App):
        return App(_subst(t.fn, name, value, fv), _subst(t.arg, name, value, fv))
    if t.var == name:
        return t
    var, body = t.var, t.body
    if var in fv:
        if name not in _fv(body):
            return t
        avoid: set[str] = set(fv)
        all_names(body, avoid)
        avoid.add(name)
        new = fresh_name(var, avoid)
        body = _subst(body, var, Var(new), frozenset((new,)))
        var = new
    body = _subst(body, name, value, fv)
    return Lambda(var, body) if isinstance(t, Lambda) else Exists(var, body)


def _conj(parts: list[Term]) -> Term:
    flat: list[Term] = []
    for p in parts:
        flat.extend(p.conjuncts if isinstance(p, And) else (p,))
    if not flat:
        raise LanguageError("empty")
    return flat[0] if len(flat) == 1 else And(tuple(flat))


def _beta(t: Term, budget: list[int]) -> Term:
    if isinstance(t, Var | Const):
        return t
    if isinstance(t, Pred):
        return Pred(t.name, tuple(_beta(a, budget) for a in t.args))
    if isinstance(t, And):
        return _conj([_beta(c, budget) for c in t.conjuncts])
    if isinstance(t, Lambda):
        return Lambda(t.var, _beta(t.body, budget))
    if isinstance(t, Exists):
        return Exists(t.var, _beta(t.body, budget))
    fn, arg = _beta(t.fn, budget), _beta(t.arg, budget)
    if isinstance(fn, Lambda):
        budget[0] -= 1
        if budget[0] < 0:
            raise LanguageError("bound")
        return _beta(_subst(fn.body, fn.var, arg, _fv(arg)), budget)
    return App(fn, arg)


def _alpha(t: Term) -> Term:
    free = _fv(t)
    names = (n for n in [*"xyzwvu", *(f"x{i}" for i in range(6, 200))] if n not in free)

    def go(u: Term, env: dict[str, str]) -> Term:
        if isinstance(u, Var):
            return Var(env.get(u.name, u.name))
        if isinstance(u, Const):
            return u
        if isinstance(u, Pred):
            return Pred(u.name, tuple(go(a, env) for a in u.args))
        if isinstance(u, And):
            return And(tuple(go(c, env) for c in u.conjuncts))
        if isinstance(u, App):
            return App(go(u.fn, env), go(u.arg, env))
        new = next(names)
        body = go(u.body, {**env, u.var: new})
        return Lambda(new, body) if isinstance(u, Lambda) else Exists(new, body)

    return go(t, {})


# ------------------------------------------------------------------ random terms
_NAMES = st.sampled_from(["x", "y", "z", "f", "x1"])


def _terms(depth: int) -> st.SearchStrategy[Term]:
    atom = st.one_of(st.builds(Var, _NAMES), st.builds(Const, st.sampled_from(["3", "amsa"])))
    if depth <= 0:
        return st.one_of(atom, st.builds(lambda n, a: Pred(n, tuple(a)),
                                         st.sampled_from(["drink", "left_rel"]),
                                         st.lists(atom, min_size=1, max_size=2)))
    sub = st.deferred(lambda: _terms(depth - 1))
    return st.one_of(
        atom,
        st.builds(lambda n, a: Pred(n, tuple(a)), st.sampled_from(["drink", "not"]),
                  st.lists(sub, min_size=1, max_size=2)),
        st.builds(lambda cs: And(tuple(cs)), st.lists(sub, min_size=1, max_size=3)),
        st.builds(Lambda, _NAMES, sub),
        st.builds(Exists, _NAMES, sub),
        st.builds(App, sub, sub),
    )


def _memoised(t: Term) -> None:
    """Fill every memo of ``t`` and its subterms that the language functions use."""
    hash(t)
    free_vars(t)
    alpha_normal(t)
    with contextlib.suppress(LanguageError):
        beta_reduce(t)


@settings(max_examples=120, deadline=None)
@given(_terms(3), _terms(2), _NAMES)
def test_memoised_functions_equal_their_definitions(t: Term, v: Term, name: str) -> None:
    for _ in range(2):  # the second round reads the memos the first one set
        assert free_vars(t) == _fv(t)
        assert substitute(t, name, v) == _subst(t, name, v, _fv(v))
        assert alpha_normal(t) == _alpha(t)
        try:
            want: Term | None = _beta(t, [2000])
        except (LanguageError, RecursionError):
            want = None
        try:
            got: Term | None = beta_reduce(t)
        except LanguageError:
            got = None
        assert got == want
        if got is not None:
            assert beta_reduce(got) is got  # a normal form is returned as it is
            assert alpha_normal(got) == _alpha(got)


@settings(max_examples=60, deadline=None)
@given(_terms(3))
def test_memos_are_invisible(t: Term) -> None:
    fresh = pickle.loads(pickle.dumps(t))
    _memoised(t)
    assert t == fresh and hash(t) == hash(fresh) and repr(t) == repr(fresh)
    again = pickle.loads(pickle.dumps(t))  # the memos are not pickled
    assert again == t and not hasattr(again, "_fv")
    assert free_vars(again) == free_vars(t)


def test_substitution_keeps_the_subterms_it_does_not_change() -> None:
    t = parse_lf("lambda x. drink(x) & exists y. left_rel(x, y) & f(y)")
    assert isinstance(t, Lambda) and isinstance(t.body, And)
    out = substitute(t.body, "f", parse_lf("lambda z. food(z)"))
    assert isinstance(out, And)
    assert out.conjuncts[0] is t.body.conjuncts[0]  # no f in drink(x)
    assert substitute(t, "g", Var("w")) is t


def test_alpha_normal_form_is_memoised_and_idempotent() -> None:
    t = parse_lf("lambda y. exists x. drink(y) & left_rel(y, x)")
    a = alpha_normal(t)
    assert format_lf(a) == "lambda x. exists y. drink(x) & left_rel(x, y)"
    assert alpha_normal(t) is a and alpha_normal(a) is a


def test_format_with_names_prints_the_renamed_term() -> None:
    t = parse_lf("lambda x. lambda y. exists z. left_rel(y, z) & x(z) & w(3)")
    names = {"x": "f", "y": "x", "z": "y"}
    assert format_lf(t, names=names) == (
        "lambda f. lambda x. exists y. left_rel(x, y) & f(y) & w(3)")
    assert format_lf(t, names={}) == format_lf(t)


def test_display_text_is_the_same_from_the_memo() -> None:
    from pipeline.language.ccg import parse_category

    t = parse_lf("lambda g. lambda x. exists y. left_rel(x, y) & g(y)")
    cat = parse_category("PP/NP")
    first = display_lf(t, cat)
    assert first == "lambda f. lambda x. exists y. left_rel(x, y) & f(y)"
    assert display_lf(t, cat) == first
    assert display_lf(t) == display_lf(pickle.loads(pickle.dumps(t)))
    assert canonical(t) == canonical(pickle.loads(pickle.dumps(t)))
