"""Grounding cases that the mutation run (scripts/mutation.sh, docs/testing.md) found
untested: the backtracking check of cyclic queries, which queries need it, computed
relations and triples inside it, and two-place LFs on a KB that cannot decide nearness."""

from __future__ import annotations

import itertools
import random

import pytest

from pipeline.grounding import Grounder, ground
from pipeline.grounding_space import Space, SpatialConfig
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import parse_lf


def _things(n: int) -> list[KBObject]:
    return [KBObject(i, f"o{i}", ("thing",)) for i in range(1, n + 1)]


def _triangle_kb() -> KnowledgeBase:
    # x left of y, y left of z, x behind z: every pair of the triangle has support on its
    # own (arc consistency keeps x in {1, 6}), but no x closes the triangle
    return KnowledgeBase.create(_things(6), {
        Relation.LEFT: [(1, 2), (2, 3), (6, 5), (5, 4)],
        Relation.BEHIND: [(1, 4), (6, 3)]})


_TRIANGLE = "lambda x. exists y. exists z. left_rel(x, y) & left_rel(y, z) & behind_rel(x, z)"


def _brute_triangle(kb: KnowledgeBase) -> set[int]:
    return {x for x, y, z in itertools.permutations(kb.ids, 3)
            if y in kb.related(x, Relation.LEFT) and z in kb.related(y, Relation.LEFT)
            and z in kb.related(x, Relation.BEHIND)}


def test_a_triangle_whose_pairs_all_have_support_grounds_to_nothing() -> None:
    kb = _triangle_kb()
    assert _brute_triangle(kb) == set()
    assert ground(parse_lf(_TRIANGLE), kb) == frozenset()
    # closing one triangle (1 behind 3) makes 1 the answer, and only 1
    kb2 = KnowledgeBase.create(_things(6), {
        Relation.LEFT: [(1, 2), (2, 3), (6, 5), (5, 4)],
        Relation.BEHIND: [(1, 4), (6, 3), (1, 3)]})
    assert _brute_triangle(kb2) == {1}
    assert ground(parse_lf(_TRIANGLE), kb2) == frozenset({1})


@pytest.mark.parametrize("lf", [
    "lambda x. exists y. exists z. left_rel(x, y) & behind_rel(y, z)",
    "lambda x. exists y. exists z. left_rel(x, y) & behind_rel(x, z) & drink(z)",
    "lambda x. exists y. left_rel(x, y) & left_rel(y, 3)",
    "lambda x. exists y. exists z. between(x, y, z) & left_rel(y, 2)",
])
def test_tree_shaped_queries_never_backtrack(lf: str, monkeypatch: pytest.MonkeyPatch) -> None:
    kb = _triangle_kb()
    expected = Grounder(kb).ground(parse_lf(lf))

    def no_backtracking(*_args: object) -> bool:
        raise AssertionError(f"{lf} is tree-shaped: filtering alone is exact")

    monkeypatch.setattr(Grounder, "_extend", no_backtracking)
    assert Grounder(kb).ground(parse_lf(lf)) == expected


def _crossing_kb() -> KnowledgeBase:
    # 1 and 4 are each left of one object and behind another
    return KnowledgeBase.create(_things(4), {Relation.LEFT: [(1, 2), (4, 3)],
                                             Relation.BEHIND: [(1, 3), (4, 2)]})


@pytest.mark.parametrize("lf, kb", [
    ("lambda x. exists y. left_rel(x, y) & behind_rel(x, y)", _crossing_kb()),
    (_TRIANGLE, _triangle_kb()),
])
def test_cyclic_queries_are_checked_by_backtracking(lf: str, kb: KnowledgeBase,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[object] = []
    original = Grounder._extend

    def counting(self: Grounder, *args: object) -> bool:
        calls.append(args)
        return original(self, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(Grounder, "_extend", counting)
    assert Grounder(kb).ground(parse_lf(lf)) == frozenset()
    assert calls


def _geo_kb() -> KnowledgeBase:
    # a row of boxes along y (0.06 m wide), some close together, one off the row
    s = (0.06, 0.06, 0.12)
    ys = (0.30, 0.20, 0.13, 0.00, -0.07, -0.30)
    objs = [KBObject(i + 1, f"o{i + 1}", ("thing",), (0.60, y, 0.06), s)
            for i, y in enumerate(ys)]
    objs.append(KBObject(7, "o7", ("thing",), (0.85, 0.05, 0.06), s))
    objs.append(KBObject(8, "o8", ("thing",), (0.60, -0.90, 0.06), s))  # near nothing
    return KnowledgeBase.create(objs, {})


def test_a_triple_inside_a_cycle_is_checked_on_the_whole_assignment() -> None:
    # x between y and z, with y near z: the triple and the near edge close a cycle
    kb = _geo_kb()
    space = Space(kb, SpatialConfig())
    triples, _ = space.between()
    near, _ = space.near("near")
    expected = {x for x, y, z in triples if (y, z) in near}
    assert expected and expected != set(kb.ids)
    lf = parse_lf("lambda x. exists y. exists z. between(x, y, z) & near_rel(y, z)")
    assert set(ground(lf, kb)) == expected


def test_two_place_forms_give_the_possible_pairs_of_an_undecided_relation() -> None:
    # no positions: nearness is undecided, so the pairs are the possible ones, as ground's
    kb = KnowledgeBase.create(_things(4), {Relation.LEFT: [(1, 2), (2, 3)]})
    g = Grounder(kb)
    pairs = g.ground_relation(parse_lf("lambda x. lambda y. near_rel(x, y)"))
    for b in kb.ids:
        one = g.ground(parse_lf(f"lambda x. near_rel(x, {b})"))
        assert {a for a, bb in pairs if bb == b} == set(one)
    assert pairs and g.evaluate(parse_lf("lambda x. near_rel(x, 1)")).certain == frozenset()


@pytest.mark.parametrize("lf", [
    "lambda x. left_rel(x, x)",
    "lambda x. exists y. left_rel(x, y) & behind_rel(y, y)",
    "lambda x. near_rel(x, x)",
])
def test_an_object_is_never_related_to_itself(lf: str) -> None:
    # some objects have relations and some none; r(v, v) holds for none of them
    kb = KnowledgeBase.create(_things(4), {Relation.LEFT: [(1, 2), (2, 3)],
                                           Relation.BEHIND: [(2, 1)]})
    assert ground(parse_lf(lf), kb) == frozenset()
    assert ground(parse_lf(lf), _geo_kb()) == frozenset()


_RELS = (Relation.LEFT, Relation.BEHIND)


def _sparse_kb(rng: random.Random, n: int = 6, pairs: int = 7) -> KnowledgeBase:
    relations: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    used: set[tuple[frozenset[int], Relation]] = set()
    while sum(map(len, relations.values())) < pairs:
        x, y = rng.sample(range(1, n + 1), 2)
        rel = rng.choice(_RELS)
        if (frozenset((x, y)), rel) not in used:
            used.add((frozenset((x, y)), rel))
            relations[rel].append((x, y))
    objects = [KBObject(i, f"o{i}", (rng.choice(("a", "b")),)) for i in range(1, n + 1)]
    return KnowledgeBase.create(objects, relations)


def _chain(rng: random.Random) -> tuple[str, list[tuple[str, str, str]], str]:
    """A random chain x - y - z - w (atoms in random order and directions) ending in a
    category, and its atoms for the brute-force evaluation."""
    names = ["x", "y", "z", "w"]
    atoms = []
    for u, v in itertools.pairwise(names):
        rel = rng.choice(_RELS).predicate
        atoms.append((rel, u, v) if rng.random() < 0.5 else (rel, v, u))
    rng.shuffle(atoms)
    cat = rng.choice(("a", "b"))
    body = " & ".join(f"{r}({u}, {v})" for r, u, v in atoms)
    return f"lambda x. exists y. exists z. exists w. {body} & {cat}(w)", atoms, cat


def test_filtering_reaches_the_fixpoint_on_sparse_chains() -> None:
    # each change of a domain must travel the whole chain, whichever end it starts from
    rng = random.Random(15)
    by_predicate = {r.predicate: r for r in Relation}
    for _ in range(60):
        kb = _sparse_kb(rng)
        lf, atoms, cat = _chain(rng)
        expected = set()
        for xs in itertools.product(kb.ids, repeat=4):
            env = dict(zip("xyzw", xs, strict=True))
            if kb.object(env["w"]).has_category(cat) and all(
                    env[v] in kb.related(env[u], by_predicate[r]) for r, u, v in atoms):
                expected.add(env["x"])
        assert set(ground(parse_lf(lf), kb)) == expected, lf


def test_what_a_triple_removes_travels_on_along_the_relations() -> None:
    # between(y, z, w) restricts y after the relation atoms have filtered x by y
    rng = random.Random(16)
    lf = parse_lf("lambda x. exists y. exists z. exists w. "
                  "behind_rel(x, y) & between(y, z, w) & a(z) & b(w)")
    checked = 0
    for _ in range(40):
        kb = _sparse_kb(rng, pairs=9)
        triples, _ = Space(kb, SpatialConfig()).between()
        expected = {x for x in kb.ids for y, z, w in triples
                    if y in kb.related(x, Relation.BEHIND)
                    and kb.object(z).has_category("a") and kb.object(w).has_category("b")}
        checked += bool(expected)
        assert set(ground(lf, kb)) == expected
    assert checked >= 5


def test_random_triangles_on_sparse_kbs_match_a_brute_force_evaluation() -> None:
    # every atom is checked once both its variables have values, in whatever order the
    # canonical form lists the atoms
    cycle = "xyz"
    rng = random.Random(17)
    by_predicate = {r.predicate: r for r in Relation}
    nonempty = 0
    for _ in range(60):
        kb = _sparse_kb(rng, pairs=10)
        atoms = []
        for u, v in zip(cycle, cycle[1:] + cycle[0], strict=True):
            rel = rng.choice(_RELS).predicate
            atoms.append((rel, u, v) if rng.random() < 0.5 else (rel, v, u))
        rng.shuffle(atoms)
        lf = ("lambda x. " + "".join(f"exists {v}. " for v in cycle[1:])
              + " & ".join(f"{r}({u}, {v})" for r, u, v in atoms))
        expected = set()
        for xs in itertools.product(kb.ids, repeat=len(cycle)):
            env = dict(zip(cycle, xs, strict=True))
            if all(env[v] in kb.related(env[u], by_predicate[r]) for r, u, v in atoms):
                expected.add(env["x"])
        nonempty += bool(expected)
        assert set(ground(parse_lf(lf), kb)) == expected, lf
    assert nonempty >= 10


def _crossing_near_kb(extra: list[tuple[int, int]]) -> KnowledgeBase:
    """1 and 3 are left of 2 and 4 crosswise: 1 left of 2 but near 4, 3 left of 4 but near
    2 (boxes of 10 cm, gaps of 15 cm, the next object a metre away); 2 and 4 are both left
    of 5. ``near_rel`` is computed from the positions (``SpatialConfig.near_m`` 0.20 m)."""
    size = (0.1, 0.1, 0.1)
    at = {1: (1.0, 0.25, 0.8), 2: (0.0, 0.0, 0.8), 3: (0.0, 0.25, 0.8),
          4: (1.0, 0.0, 0.8), 5: (0.5, -3.0, 0.8)}
    objects = [KBObject(i, f"o{i}", ("thing",), p, size) for i, p in at.items()]
    return KnowledgeBase.create(objects, {Relation.LEFT: [(1, 2), (3, 4), (2, 5), (4, 5),
                                                          *extra]})


def test_an_edge_to_a_later_variable_does_not_hide_the_edges_after_it() -> None:
    # y's atoms: left_rel(y, 5) reaches the constant 5, which gets its value last, and
    # near_rel(x, y) is a computed relation, listed after every atom: skipping the rest of
    # y's atoms at the first one whose other end has no value yet would never check
    # near_rel(x, y). Every pair passes arc consistency (1 has a y left of it and a y
    # near it, each left of 5), only the joint check removes 1 and 3.
    lf = parse_lf("lambda x. exists y. left_rel(x, y) & near_rel(x, y) & left_rel(y, 5)")
    assert Space(_crossing_near_kb([]), SpatialConfig()).near("near")[0] == {
        (1, 4), (4, 1), (2, 3), (3, 2)}
    assert ground(lf, _crossing_near_kb([])) == frozenset()
    # 1 left of 4 too: now 4 is a y for 1, and only 1 is an answer
    assert ground(lf, _crossing_near_kb([(1, 4)])) == frozenset({1})
