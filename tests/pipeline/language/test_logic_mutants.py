"""Capture-avoiding substitution where the first fresh name is taken, and under
predicates, conjunctions and applications that hold binders (issue 15: the mutation run
found these untested)."""

from __future__ import annotations

import pytest

from pipeline.language.equality import alpha_equal
from pipeline.language.errors import LanguageError
from pipeline.language.reduction import _MAX_REDUCTION_STEPS, beta_reduce
from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var
from pipeline.language.variables import free_vars, substitute

x, y, y1, z = Var("x"), Var("y"), Var("y1"), Var("z")


@pytest.mark.parametrize("body, expected", [
    # y1 occurs free in the body in each kind of term: renaming y to y1 would capture it
    (Pred("p", (x, y, y1)), Pred("p", (y, Var("w"), y1))),
    (And((Pred("p", (x, y)), Pred("q", (y1,)))), And((Pred("p", (y, Var("w"))), Pred("q", (y1,))))),
    (App(y1, Pred("p", (x, y))), App(y1, Pred("p", (y, Var("w"))))),
    (App(Pred("p", (x, y)), y1), App(Pred("p", (y, Var("w"))), y1)),
    (Lambda("z", Pred("p", (x, y, y1, z))), Lambda("z", Pred("p", (y, Var("w"), y1, z)))),
    (Exists("z", Pred("p", (x, y, y1, z))), Exists("z", Pred("p", (y, Var("w"), y1, z)))),
])
def test_the_renamed_binder_avoids_every_name_of_the_body(body: Term, expected: Term) -> None:
    got = substitute(Lambda("y", body), "x", y)
    assert free_vars(got) == {"y", "y1"}
    assert isinstance(got, Lambda) and got.var not in {"x", "y", "y1"}
    assert alpha_equal(got, Lambda("w", expected))


@pytest.mark.parametrize("make", [
    lambda t: Pred("rank_left", (x, t, Var("k"))),
    lambda t: And((Pred("drink", (x,)), Pred("or", (t,)))),
    lambda t: App(t, x),
    lambda t: App(x, t),
])
def test_substitution_renames_binders_inside_any_term(make: object) -> None:
    # a lambda as a predicate's argument (ranks, not/or), inside a conjunction, on
    # either side of an application: its binder y must not capture the y substituted
    inner = Lambda("y", Pred("p", (y, x)))
    got = substitute(make(inner), "x", y)  # type: ignore[operator]
    assert "y" in free_vars(got)
    want = make(Lambda("v", Pred("p", (Var("v"), y))))  # type: ignore[operator]
    assert alpha_equal(got, substitute(want, "x", y))


def _redex(arg: Term) -> Term:
    return App(Lambda("v", Pred("p", (Var("v"),))), arg)


def test_redexes_inside_predicates_and_conjunctions_are_reduced() -> None:
    c = Const("c")
    assert beta_reduce(Pred("rank_left", (x, _redex(c), z))) == Pred(
        "rank_left", (x, Pred("p", (c,)), z))
    assert beta_reduce(And((_redex(x), Pred("q", (x,))))) == And(
        (Pred("p", (x,)), Pred("q", (x,))))
    # the normal form of a normal form is itself, and reducing twice changes nothing
    once = beta_reduce(And((_redex(x), _redex(y))))
    assert beta_reduce(once) == once == And((Pred("p", (x,)), Pred("p", (y,))))


def test_a_reduction_that_drops_a_free_variable_knows_it() -> None:
    got = beta_reduce(App(Lambda("v", Const("c")), y))
    assert got == Const("c") and free_vars(got) == frozenset()


def test_the_step_bound_is_exact() -> None:
    # flat conjunctions of independent redexes: n steps, no deep recursion
    assert beta_reduce(And(tuple(_redex(Const(f"c{i}")) for i in range(_MAX_REDUCTION_STEPS))))
    with pytest.raises(LanguageError, match="step bound exceeded"):
        beta_reduce(And(tuple(_redex(Const(f"c{i}"))
                              for i in range(_MAX_REDUCTION_STEPS + 1))))


def test_a_redex_as_the_first_argument_and_a_conjunction_of_one() -> None:
    c = Const("c")
    assert beta_reduce(Pred("q", (_redex(c), x))) == Pred("q", (Pred("p", (c,)), x))
    assert beta_reduce(And((Pred("q", (x,)),))) == Pred("q", (x,))
    # a redex inside the argument of an application that does not reduce
    assert beta_reduce(App(x, _redex(c))) == App(x, Pred("p", (c,)))


def test_a_predicate_whose_only_argument_is_a_redex_is_reduced() -> None:
    c = Const("c")
    assert beta_reduce(Pred("not", (_redex(c),))) == Pred("not", (Pred("p", (c,)),))
    assert beta_reduce(Pred("q", (_redex(c), _redex(x)))) == Pred(
        "q", (Pred("p", (c,)), Pred("p", (x,))))


def test_two_nested_binders_renamed_in_one_substitution_stay_distinct() -> None:
    # x := y(z) under lambda y. lambda z.: both binders would capture, both are renamed,
    # and the inner new name must not capture the outer one
    got = substitute(Lambda("y", Lambda("z", Pred("p", (x, y, z)))), "x", App(y, z))
    a, b = Var("a"), Var("b")
    assert alpha_equal(got, Lambda("a", Lambda("b", Pred("p", (App(y, z), a, b)))))
    assert free_vars(got) == {"y", "z"}
    assert isinstance(got, Lambda) and isinstance(got.body, Lambda)
    names = {got.var, got.body.var}
    assert len(names) == 2 and all(isinstance(n, str) and n for n in names)
    assert not names & {"x", "y", "z"}
