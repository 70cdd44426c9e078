"""CCG categories and combinators."""

from __future__ import annotations

import pytest

from pipeline.language import App, Var, beta_reduce, format_lf, parse_lf
from pipeline.language.ccg import (
    COMBINATORS,
    Functor,
    Primitive,
    format_category,
    parse_category,
    type_raise,
    unify,
)
from pipeline.language.errors import LanguageError


@pytest.mark.parametrize("text", [
    "N", "NP", "S[dcl]", "PP/NP", "(S[dcl]\\NP)/PP", "(N\\N)/(S[dcl]\\NP)",
    "(S[q]/(S[dcl]\\NP))/N", "S[req]\\S[req]",
])
def test_category_round_trip(text: str) -> None:
    cat = parse_category(text)
    assert format_category(cat) == text
    assert parse_category(format_category(cat)) == cat


def test_slashes_associate_left() -> None:
    assert parse_category("S/NP/N") == Functor(Functor(Primitive("S"), "/", Primitive("NP")),
                                               "/", Primitive("N"))


@pytest.mark.parametrize("bad", ["", "N/", "(N", "N)", "/N", "N[", "N$"])
def test_bad_category(bad: str) -> None:
    with pytest.raises(LanguageError):
        parse_category(bad)


def test_features_unify_when_unspecified() -> None:
    assert unify(parse_category("S"), parse_category("S[req]"))
    assert unify(parse_category("S[req]"), parse_category("S"))
    assert not unify(parse_category("S[req]"), parse_category("S[dcl]"))
    assert not unify(parse_category("NP"), parse_category("N"))
    assert not unify(parse_category("N/N"), parse_category("N\\N"))


def _sem(text: str):
    return parse_lf(text)


def test_forward_and_backward_application() -> None:
    fa, ba = COMBINATORS[">"], COMBINATORS["<"]
    det = parse_category("NP/N")
    out = fa.combine(det, _sem("lambda f. f"), parse_category("N"), _sem("lambda x. drink(x)"))
    assert out is not None and out[0] == parse_category("NP")
    assert format_lf(out[1]) == "lambda x. drink(x)"
    assert fa.combine(parse_category("N"), _sem("lambda x. drink(x)"), det,
                      _sem("lambda f. f")) is None
    mod = parse_category("N\\N")
    out = ba.combine(parse_category("N"), _sem("lambda x. drink(x)"), mod,
                     _sem("lambda f. lambda x. f(x) & box(x)"))
    assert out is not None and out[0] == parse_category("N")
    assert format_lf(out[1]) == "lambda x. drink(x) & box(x)"


def test_composition() -> None:
    fc, bc = COMBINATORS[">B"], COMBINATORS["<B"]
    out = fc.combine(parse_category("S[req]/NP"), _sem("lambda f. f"),
                     parse_category("NP/N"), _sem("lambda f. f"))
    assert out is not None and out[0] == parse_category("S[req]/N")
    assert format_lf(beta_reduce(App(out[1], _sem("lambda x. food(x)")))) == (
        "lambda x. food(x)")
    out = bc.combine(parse_category("N\\N"), _sem("lambda f. lambda x. f(x) & box(x)"),
                     parse_category("N\\N"), _sem("lambda f. lambda x. f(x) & can(x)"))
    assert out is not None and out[0] == parse_category("N\\N")
    applied = beta_reduce(App(out[1], _sem("lambda x. drink(x)")))
    assert format_lf(applied) == "lambda x. drink(x) & box(x) & can(x)"


def test_type_raising() -> None:
    rule = type_raise(parse_category("NP"), parse_category("S"))
    assert rule.target == parse_category("S/(S\\NP)")
    res = rule.apply(parse_category("NP"), Var("a"))
    assert res is not None
    assert format_lf(beta_reduce(App(res[1], _sem("lambda v. v")))) == "a"
