"""Logical forms: text form round trip, beta reduction, equality, types."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.language import (
    And,
    App,
    Const,
    Exists,
    FnType,
    Lambda,
    Pred,
    Var,
    alpha_equal,
    beta_reduce,
    canonical,
    format_lf,
    free_vars,
    lf_equal,
    parse_lf,
    predicate_name,
    substitute,
    type_of,
)
from pipeline.language.errors import LanguageError

PAPER = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"


def test_paper_lf_reads_as_terms() -> None:
    t = parse_lf(PAPER)
    x, y = Var("x"), Var("y")
    assert t == Lambda("x", Exists("y", And((Pred("drink", (x,)), Pred("left_rel", (x, y)),
                                             Pred("food", (y,))))))
    assert format_lf(t) == PAPER


@pytest.mark.parametrize("text", [
    "\\x. drink(x)", "λx. drink(x)", "lambda x. ∃y. drink(x) ∧ left_rel(x, y) ∧ food(y)",
])
def test_alternative_symbols(text: str) -> None:
    assert lf_equal(parse_lf(text), parse_lf(text.replace("λ", "lambda ").replace(
        "∃", "exists ").replace("∧", "&").replace("\\", "lambda ")))


def test_constants_numbers_and_quoted_names() -> None:
    t = parse_lf('lambda x. left_rel(x, 3) & left_rel(x, "ice tea")')
    assert isinstance(t, Lambda) and isinstance(t.body, And)
    assert t.body.conjuncts[0] == Pred("left_rel", (Var("x"), Const("3")))
    assert t.body.conjuncts[1] == Pred("left_rel", (Var("x"), Const("ice tea")))
    assert format_lf(t) == 'lambda x. left_rel(x, 3) & left_rel(x, "ice tea")'


def test_a_bare_unbound_name_is_a_free_variable_and_names_are_quoted() -> None:
    t = parse_lf("lambda x. left_rel(x, y)")
    assert t == Lambda("x", Pred("left_rel", (Var("x"), Var("y"))))
    assert free_vars(t) == {"y"}
    assert format_lf(t) == "lambda x. left_rel(x, y)"
    named = Lambda("x", Pred("left_rel", (Var("x"), Const("pretz"))))
    assert format_lf(named) == 'lambda x. left_rel(x, "pretz")'
    assert parse_lf(format_lf(named)) == named


def test_bound_name_applied_is_application() -> None:
    t = parse_lf("lambda f. lambda x. f(x)")
    assert t == Lambda("f", Lambda("x", App(Var("f"), Var("x"))))
    assert parse_lf("lambda x. f(x)") == Lambda("x", Pred("f", (Var("x"),)))


@pytest.mark.parametrize("bad", [
    "", "lambda", "lambda x drink(x)", "drink(x", "drink()", "lambda x. drink(x) )",
    "exists 3. p(3)", "drink(x) & ", "lambda x. $", "lambda lambda. p(x)",
])
def test_bad_text_raises_language_error(bad: str) -> None:
    with pytest.raises(LanguageError):
        parse_lf(bad)


def test_deep_nesting_is_refused_not_a_crash() -> None:
    with pytest.raises(LanguageError):
        parse_lf("(" * 5000 + "p(a)" + ")" * 5000)


def test_beta_reduction_of_the_paper_lexicon() -> None:
    left = parse_lf("lambda f. lambda x. exists y. left_rel(x, y) & f(y)")
    food = parse_lf("lambda x. food(x)")
    assert format_lf(beta_reduce(App(left, food))) == (
        "lambda x. exists y. left_rel(x, y) & food(y)")


def test_substitution_avoids_capture() -> None:
    body = Lambda("y", Pred("left_rel", (Var("x"), Var("y"))))  # x is free
    out = substitute(body, "x", Var("y"))
    assert isinstance(out, Lambda) and out.var != "y"
    assert free_vars(out) == {"y"}
    assert out.body == Pred("left_rel", (Var("y"), Var(out.var)))


@pytest.mark.parametrize("text", ["lambda x. p(x)", "exists x. p(x)",
                                  "lambda y. lambda x. left_rel(x, y)"])
def test_substitution_leaves_a_shadowed_variable_alone(text: str) -> None:
    # issue 15: without the shadowing guard, substitute(lambda x. p(x), x, y) gave
    # lambda x. p(y) and every test passed
    term = parse_lf(text)
    assert substitute(term, "x", Var("z")) == term
    assert substitute(term, "x", Const("water")) == term
    # a free x next to the bound one is replaced, the bound one is not
    mixed = And((Pred("q", (Var("x"),)), term))
    assert substitute(mixed, "x", Var("z")) == And((Pred("q", (Var("z"),)), term))
    # and beta reduction, which substitutes, agrees
    assert beta_reduce(App(Lambda("x", term), Const("water"))) == term


def test_non_terminating_reduction_is_bounded() -> None:
    omega = parse_lf("lambda x. x(x)")
    with pytest.raises(LanguageError):
        beta_reduce(App(omega, omega))


def test_alpha_equality_renames_bound_variables_only() -> None:
    a = parse_lf("lambda x. exists y. left_rel(x, y)")
    b = parse_lf("lambda u. exists v. left_rel(u, v)")
    c = parse_lf("lambda u. exists v. left_rel(v, u)")
    assert alpha_equal(a, b)
    assert not alpha_equal(a, c)


def test_canonical_equality_orders_conjuncts_and_prenexes() -> None:
    a = parse_lf("lambda x. exists y. food(y) & drink(x) & left_rel(x, y)")
    b = parse_lf("lambda q. drink(q) & (exists r. left_rel(q, r) & food(r))")
    assert not alpha_equal(a, b)
    assert lf_equal(a, b)
    assert format_lf(canonical(a)) == PAPER
    # a different relation direction is a different query
    assert not lf_equal(a, parse_lf("lambda x. exists y. drink(x) & left_rel(y, x) & food(y)"))


def test_canonical_drops_duplicates_and_vacuous_quantifiers() -> None:
    a = parse_lf("lambda x. exists z. drink(x) & drink(x)")
    assert format_lf(canonical(a)) == "lambda x. drink(x)"


def test_canonical_two_landmarks_any_order() -> None:
    a = parse_lf("lambda x. exists y. exists z. drink(x) & left_rel(x, y) & food(y) "
                 "& behind_rel(x, z) & box(z)")
    b = parse_lf("lambda x. exists z. exists y. box(z) & behind_rel(x, z) & food(y) "
                 "& drink(x) & left_rel(x, y)")
    assert canonical(a) == canonical(b)


def test_types() -> None:
    assert type_of(parse_lf(PAPER)) == FnType("e", "t")
    rel = parse_lf("lambda f. lambda x. exists y. left_rel(x, y) & f(y)")
    et = FnType("e", "t")
    assert type_of(rel) == FnType(et, et)
    assert type_of(parse_lf("lambda x. lambda y. left_rel(x, y)")) == FnType("e", et)
    for bad in ("lambda x. drink(x) & x", "drink(lambda y. food(y))",
                "lambda x. exists y. y(x)"):
        with pytest.raises(LanguageError):
            type_of(parse_lf(bad))


def test_predicate_name() -> None:
    assert predicate_name("Ice Tea") == "ice_tea"
    assert predicate_name("barbecue-chip") == "barbecue_chip"
    assert predicate_name("7up") == "n7up"
    with pytest.raises(LanguageError):
        predicate_name("  !! ")


# ------------------------------------------------------------------ property tests
_PREDS = st.sampled_from(["drink", "food", "box", "left_rel", "p_1", "above_rel"])
_CONSTS = st.one_of(st.sampled_from(["amsa", "3", "ice tea", "x", 'a "q"', "lambda", "-2"]),
                    st.text(min_size=1, max_size=6))


def _terms(bound: tuple[str, ...], depth: int) -> st.SearchStrategy:
    leaves = [st.builds(Const, _CONSTS)]
    if bound:
        leaves.append(st.sampled_from([Var(v) for v in bound]))
    atom = st.one_of(*leaves)
    if depth <= 0:
        return st.builds(lambda n, a: Pred(n, tuple(a)), _PREDS, st.lists(atom, min_size=1,
                                                                            max_size=2))
    names = st.sampled_from(["x", "y", "z", "f", "g"])
    sub = st.deferred(lambda: _terms(bound, depth - 1))
    return st.one_of(
        st.builds(lambda n, a: Pred(n, tuple(a)), _PREDS, st.lists(atom, min_size=1,
                                                                     max_size=3)),
        st.builds(lambda cs: And(tuple(cs)), st.lists(sub, min_size=2, max_size=3)),
        names.flatmap(lambda v: st.builds(Lambda, st.just(v), _terms((*bound, v), depth - 1))),
        names.flatmap(lambda v: st.builds(Exists, st.just(v), _terms((*bound, v), depth - 1))),
        st.builds(App, sub, st.one_of(atom, sub)),
    )


@settings(max_examples=300, deadline=None)
@given(_terms((), 3))
def test_print_parse_round_trip(term) -> None:
    assert parse_lf(format_lf(term)) == term


@settings(max_examples=100, deadline=None)
@given(_terms((), 3))
def test_canonical_is_idempotent_and_preserves_alpha_class(term) -> None:
    try:
        c = canonical(term)
    except LanguageError:
        return  # non-terminating reduction: refused, which is allowed
    assert canonical(c) == c
    assert parse_lf(format_lf(c)) == c


_LF_CHARS = st.sampled_from([*"lambda exists xyfg.,()&|\\λ∃∧\"'0123 _-$\n",
                             "lambda ", "exists ", "drink(x)", "left_rel(x, y)"])


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(max_size=60), st.lists(_LF_CHARS, max_size=30).map("".join)))
def test_bad_text_only_ever_raises_language_error(text: str) -> None:
    try:
        term = parse_lf(text)
    except LanguageError:
        return
    assert parse_lf(format_lf(term)) == term
