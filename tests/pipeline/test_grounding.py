"""Grounding (Sect. 3.3) on the Table 1 KB, against a brute-force evaluator on random KBs."""

from __future__ import annotations

import itertools
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.errors import PipelineError
from pipeline.grounding import (
    FreeVariableError,
    Grounder,
    GroundingError,
    ground,
    ground_relation,
)
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import (
    And,
    Const,
    Exists,
    Lambda,
    Pred,
    SemanticParser,
    Term,
    Var,
    parse_lf,
    predicate_name,
)


@pytest.mark.parametrize("lf, ids", [
    ("lambda x. drink(x)", {1, 2, 4, 6}),
    ("lambda x. object(x)", set(range(1, 9))),
    ("lambda x. thing(x)", set(range(1, 9))),
    ("lambda x. porridge(x)", {3}),
    ("lambda x. ice_tea(x)", {2}),
    ("lambda x. barbecue_chip(x)", {7}),
    ("lambda x. spaceship(x)", set()),
    ("lambda x. exists y. drink(x) & right_rel(x, y) & food(y)", {4}),
    ("lambda x. exists y. food(x) & left_rel(x, y) & drink(y)", {3}),
    ("lambda x. exists y. drink(x) & left_rel(x, y) & food(y)", {1, 6}),
    ("lambda x. exists y. food(x) & below_rel(x, y) & box(y)", {3}),
    ("lambda x. exists y. box(x) & above_rel(x, y) & can(y)", {2}),
    ("lambda x. left_rel(x, 4)", {1, 2, 3}),
    ('lambda x. behind_rel(x, "water")', {1, 2, 3}),
    ("lambda x. exists y. exists z. can(x) & behind_rel(x, y) & water(y) & right_rel(x, z)"
     " & amsa(z)", {3}),
    # nested: the snack left of a drink which is in front of the amsa (6 is in front of 1)
    ("lambda x. exists y. exists z. snack(x) & left_rel(x, y) & drink(y) & front_rel(y, z)"
     " & amsa(z)", {5}),
    # a cycle: x left of y, y left of z, x left of z, z a box
    ("lambda x. exists y. exists z. left_rel(x, y) & left_rel(y, z) & left_rel(x, z) & box(z)",
     {1}),
    # two atoms on one pair
    ("lambda x. exists y. left_rel(x, y) & behind_rel(x, y)", set()),
])
def test_table1(table1_kb: KnowledgeBase, lf: str, ids: set[int]) -> None:
    assert ground(parse_lf(lf), table1_kb) == ids


def test_paper_sentences_end_to_end(table1_kb: KnowledgeBase) -> None:
    parser = SemanticParser.default()
    g = Grounder(table1_kb)
    for sentence, ids in [("the drink to the right of a food", {4}),
                          ("the food to the left of a drink", {3}),
                          ("I want the drink which is to the left of a food", {1, 6}),
                          ("I want food", {3, 8}),
                          ("The food is below a box", {3}),
                          ("Tell me what objects are on the table?", set(range(1, 9)))]:
        assert g.ground(parser.parse(sentence)[0].lf) == ids, sentence


def test_relation_grounding(table1_kb: KnowledgeBase) -> None:
    assert ground_relation(parse_lf("lambda x. lambda y. above_rel(x, y)"), table1_kb) == {
        (2, 3)}
    assert ground_relation(parse_lf("lambda x. lambda y. left_rel(x, y)"), table1_kb) == \
        table1_kb.pairs(Relation.LEFT)


@pytest.mark.parametrize("lf, match", [
    ("lambda x. lambda y. left_rel(x, y)", "expected 1 lambda"),
    ('drink("amsa")', "expected 1 lambda"),
    ("lambda x. touching_rel(x, 3)", "unknown relation"),
    ("lambda x. p(x, x, x)", "takes 3 arguments"),
    ("lambda x. lambda f. f(x)", "expected 1 lambda"),
])
def test_outside_the_fragment(table1_kb: KnowledgeBase, lf: str, match: str) -> None:
    with pytest.raises(GroundingError, match=match):
        ground(parse_lf(lf), table1_kb)


@pytest.mark.parametrize("lf, free", [
    ("lambda x. left_rel(x, y)", "y"),  # issue 7.9: was the empty set
    ("lambda x. exists y. left_rel(x, y) & behind_rel(y, z) & box(z)", "z"),
    ("lambda x. drink(w) & food(x)", "w"),
    ("lambda x. left_rel(x, pretz)", "pretz"),  # a name must be quoted: "pretz"
])
def test_a_free_variable_is_an_error_not_the_empty_set(table1_kb: KnowledgeBase, lf: str,
                                                        free: str) -> None:
    with pytest.raises(FreeVariableError, match=f"free variable {free}") as info:
        ground(parse_lf(lf), table1_kb)
    assert isinstance(info.value, GroundingError | PipelineError)



def test_a_free_variable_in_a_relation_query_is_an_error(table1_kb: KnowledgeBase) -> None:
    with pytest.raises(FreeVariableError, match="free variable z"):
        ground_relation(parse_lf("lambda x. lambda y. left_rel(x, z)"), table1_kb)


def test_quoted_names_and_ids_are_constants(table1_kb: KnowledgeBase) -> None:
    assert ground(parse_lf('lambda x. left_rel(x, "pretz")'), table1_kb) == \
        ground(parse_lf("lambda x. left_rel(x, 5)"), table1_kb)


# ------------------------------------------------------------------ brute force
def _brute(lf: Term, kb: KnowledgeBase) -> set[int]:
    """Naive evaluation: every assignment of every variable."""
    assert isinstance(lf, Lambda)
    head, body = lf.var, lf.body
    evars: list[str] = []
    while isinstance(body, Exists):
        evars.append(body.var)
        body = body.body
    atoms = body.conjuncts if isinstance(body, And) else (body,)
    ids = kb.ids
    rel = {r.predicate: kb.pairs(r) for r in Relation}

    def holds(a: Term, env: dict[str, int]) -> bool:
        assert isinstance(a, Pred)
        vals = [env[t.name] if isinstance(t, Var) else int(t.name) for t in a.args]  # type: ignore[union-attr]
        if len(vals) == 2:
            return (vals[0], vals[1]) in rel[a.name]
        o = kb.object(vals[0])
        return a.name in ("object", "thing") or a.name in o.categories or (
            predicate_name(o.name) == a.name)

    out = set()
    for x in ids:
        for combo in itertools.product(ids, repeat=len(evars)):
            env = {head: x, **dict(zip(evars, combo, strict=True))}
            if all(holds(a, env) for a in atoms):
                out.add(x)
                break
    return out


def _random_kb(rng: random.Random, n: int) -> KnowledgeBase:
    cats = ["drink", "food", "snack", "box", "can", "bottle"]
    objs = [KBObject(i, f"obj {i}", tuple(rng.sample(cats, 2))) for i in range(1, n + 1)]
    rels: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    for a, b in itertools.combinations(range(1, n + 1), 2):
        for pos, neg in ((Relation.LEFT, Relation.RIGHT), (Relation.FRONT, Relation.BEHIND),
                         (Relation.ABOVE, Relation.BELOW)):
            roll = rng.random()
            if roll < 0.25:
                rels[pos].append((a, b))
            elif roll < 0.5:
                rels[neg].append((a, b))
    return KnowledgeBase.create(objs, rels)


_UNARY = st.sampled_from(["drink", "food", "snack", "box", "can", "bottle", "object", "obj_2"])
_REL = st.sampled_from([r.predicate for r in Relation])


@st.composite
def _queries(draw: st.DrawFn) -> Term:
    nvars = draw(st.integers(1, 4))
    names = ["x", "y", "z", "w"][:nvars]
    atoms: list[Term] = [Pred(draw(_UNARY), (Var("x"),))]
    for v in names[1:]:  # connect each variable to an earlier one (tree), maybe more
        other = draw(st.sampled_from(names[: names.index(v)]))
        pair = (Var(other), Var(v)) if draw(st.booleans()) else (Var(v), Var(other))
        atoms.append(Pred(draw(_REL), pair))
        atoms.append(Pred(draw(_UNARY), (Var(v),)))
    for _ in range(draw(st.integers(0, 2))):  # extra atoms may close cycles
        a, b = draw(st.sampled_from(names)), draw(st.sampled_from(names))
        if a != b:
            atoms.append(Pred(draw(_REL), (Var(a), Var(b))))
    if draw(st.booleans()):
        atoms.append(Pred(draw(_REL), (Var("x"), Const(str(draw(st.integers(1, 7)))))))
    body: Term = And(tuple(atoms)) if len(atoms) > 1 else atoms[0]
    for v in reversed(names[1:]):
        body = Exists(v, body)
    return Lambda("x", body)


@settings(max_examples=150, deadline=None)
@given(_queries(), st.integers(0, 2**32 - 1))
def test_agrees_with_brute_force(lf: Term, seed: int) -> None:
    kb = _random_kb(random.Random(seed), 7)
    assert ground(lf, kb) == _brute(lf, kb)


def test_thousand_object_chain() -> None:
    # a chain KB: object i is left of i+1 only; sparse relations, 1000 objects
    n = 1000
    objs = [KBObject(i, f"o{i}", ("drink",) if i % 2 else ("food",)) for i in range(1, n + 1)]
    kb = KnowledgeBase.create(objs, {Relation.LEFT: [(i, i + 1) for i in range(1, n)]})
    g = Grounder(kb)
    lf = parse_lf("lambda x. exists y. exists z. drink(x) & left_rel(x, y) & food(y) "
                  "& left_rel(y, z) & drink(z)")
    assert g.ground(lf) == {i for i in range(1, n - 1) if i % 2}
