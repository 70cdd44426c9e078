"""Issue 13 B: negation, superlatives and ordinals, between, nearness, disjunction.

Generated sentences are parsed and grounded on random table-top KBs and compared with an
independent evaluation of what they mean, written over the KB's rows (categories and
relation rows; ranks by trying every order of the set that agrees with the relations).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.errors import PipelineError
from pipeline.grounding import Grounder, GroundingError, SpatialConfig
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import SemanticParser, parse_lf

_CATS = ("drink", "food", "snack")
_SHAPES = ("bottle", "box", "can")
_REL_WORDS = {Relation.LEFT: "to the left of", Relation.RIGHT: "to the right of",
              Relation.FRONT: "in front of", Relation.BEHIND: "behind",
              Relation.ABOVE: "on top of", Relation.BELOW: "below"}
_MOST = {"leftmost": Relation.LEFT, "rightmost": Relation.RIGHT, "frontmost": Relation.FRONT,
         "highest": Relation.ABOVE, "lowest": Relation.BELOW}


@st.composite
def table_kbs(draw: st.DrawFn) -> KnowledgeBase:
    """Objects in rows and columns of a table (left/right within a row, front/behind
    within a column), some stacked on another: the relations of a perceived table top."""
    n = draw(st.integers(2, 6))
    objects, cells = [], []
    for i in range(1, n + 1):
        objects.append(KBObject(i, f"thing {i}", (draw(st.sampled_from(_CATS)),
                                                 draw(st.sampled_from(_SHAPES)))))
        cells.append((draw(st.integers(0, 2)), draw(st.integers(0, 3)), draw(st.integers(0, 1))))
    rel: dict[Relation, set[tuple[int, int]]] = {r: set() for r in Relation}
    for (a, (ra, ca, za)), (b, (rb, cb, zb)) in itertools.permutations(
            zip(range(1, n + 1), cells, strict=True), 2):
        if ra == rb and ca < cb:
            rel[Relation.LEFT].add((a, b))
        elif ca == cb and ra < rb:
            rel[Relation.FRONT].add((a, b))
        elif ca == cb and ra == rb and za > zb:
            rel[Relation.ABOVE].add((a, b))
    return KnowledgeBase.create(objects, rel)


def _cat(kb: KnowledgeBase, c: str) -> set[int]:
    return {o.id for o in kb.objects if c in o.categories}


def _related(kb: KnowledgeBase, r: Relation, x: int) -> set[int]:
    return set(kb.related(x, r))


def _orders_agreeing(kb: KnowledgeBase, r: Relation, members: set[int]) -> list[tuple[int, ...]]:
    """Every order of ``members`` in which x comes before y whenever a chain of r-rows
    leads from x to y (brute force over permutations)."""
    reach: dict[int, set[int]] = {}
    for x in kb.ids:
        seen, todo = set(), [x]
        while todo:
            for y in _related(kb, r, todo.pop()):
                if y not in seen:
                    seen.add(y)
                    todo.append(y)
        reach[x] = seen
    return [p for p in itertools.permutations(sorted(members))
            if all(p.index(a) < p.index(b) for a in p for b in p if b in reach[a])]


def _kth(kb: KnowledgeBase, r: Relation, members: set[int], k: int) -> tuple[set[int], set[int]]:
    """(certain, possible) k-th of ``members`` in the order of r."""
    orders = _orders_agreeing(kb, r, members)
    possible = {p[k - 1] for p in orders if len(p) >= k}
    certain = possible if len(possible) == 1 and all(len(p) >= k for p in orders) else set()
    return certain, possible


Oracle = Callable[[KnowledgeBase], tuple[set[int], set[int]]]


@st.composite
def sentences(draw: st.DrawFn) -> tuple[str, Oracle]:
    """A sentence with negation, a superlative or ordinal, or "between", and its meaning
    over the rows: ``(certain, possible)`` ids."""
    kind = draw(st.sampled_from(["not-cat", "not-rel", "but", "most", "nth", "between", "or"]))
    a, b = draw(st.sampled_from(_CATS)), draw(st.sampled_from(_SHAPES))
    r = draw(st.sampled_from(sorted(_REL_WORDS)))
    if kind == "not-cat":
        def o1(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
            got = _cat(kb, a) - _cat(kb, b)
            return got, got
        return f"the {a} that is not a {b}", o1
    if kind == "not-rel":
        def o2(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
            got = {x for x in _cat(kb, a) if not _related(kb, r, x) & _cat(kb, b)}
            return got, got
        return f"the {a} which is not {_REL_WORDS[r]} a {b}", o2
    if kind == "but":
        def o3(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
            got = _cat(kb, b) - _cat(kb, a)
            return got, got
        return f"any {b} except the {a}", o3
    if kind == "or":
        def o4(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
            got = _cat(kb, a) | _cat(kb, b)
            return got, got
        return f"a {a} or a {b}", o4
    if kind == "most":
        word = draw(st.sampled_from(sorted(_MOST)))

        def o5(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
            return _kth(kb, _MOST[word], _cat(kb, a), 1)
        return f"the {word} {a}", o5
    if kind == "nth":
        k = draw(st.integers(1, 3))
        side = draw(st.sampled_from(["left", "right"]))
        word = ("first", "second", "third")[k - 1]

        def o6(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
            rel = Relation.LEFT if side == "left" else Relation.RIGHT
            return _kth(kb, rel, _cat(kb, b), k)
        return f"the {word} {b} from the {side}", o6
    c = draw(st.sampled_from(_SHAPES))

    def o7(kb: KnowledgeBase) -> tuple[set[int], set[int]]:
        got = set()
        for x in _cat(kb, a):
            for y in _cat(kb, b) - {x}:
                for z in _cat(kb, c) - {x, y}:
                    for axis in (Relation.LEFT, Relation.FRONT, Relation.ABOVE):
                        # rows are closed under chains here: one step is the whole chain
                        if (x in _related(kb, axis, y) and z in _related(kb, axis, x)) or (
                                x in _related(kb, axis, z) and y in _related(kb, axis, x)):
                            got.add(x)
        return got, got
    return f"the {a} between a {b} and a {c}", o7


_PARSER = SemanticParser.default()


@settings(max_examples=60, deadline=None)
@given(table_kbs(), sentences())
def test_generated_sentences_ground_like_the_rows(kb: KnowledgeBase,
                                                  sentence: tuple[str, Oracle]) -> None:
    text, oracle = sentence
    best = _PARSER.parse(text, k=1)[0]
    assert best.complete, (text, best.skipped)
    got = Grounder(kb).evaluate(best.lf)
    certain, possible = oracle(kb)
    assert (set(got.certain), set(got.ids)) == (certain, possible), (text, best.lf_text)
    assert got.decided == (certain == possible)


# ---------------------------------------------------------------------- geometry
def _geo_kb() -> KnowledgeBase:
    # x forward (front = smaller x), y left, z up; boxes 0.06 m wide
    s = (0.06, 0.06, 0.12)
    objs = [KBObject(1, "a", ("drink", "bottle"), (0.60, 0.30, 0.06), s),
            KBObject(2, "b", ("drink", "can"), (0.60, 0.10, 0.06), s),
            KBObject(3, "c", ("food", "can"), (0.60, -0.10, 0.06), s),
            KBObject(4, "d", ("drink", "box"), (0.60, 0.17, 0.06), s),
            KBObject(5, "e", ("snack", "box"), (0.80, 0.10, 0.30), s)]
    return KnowledgeBase.create(objs, {})


@pytest.mark.parametrize("lf, ids, decided", [
    ("lambda x. rank_left(x, lambda y. drink(y), 1)", {1}, True),
    ("lambda x. rank_left(x, lambda y. drink(y), 2)", {4}, True),
    ("lambda x. rank_right(x, lambda y. drink(y), 1)", {2}, True),
    ("lambda x. rank_front(x, lambda y. object(y), 1)", {1, 2, 3, 4}, False),  # tied in x
    ("lambda x. rank_above(x, lambda y. box(y), 1)", {5}, True),
    ("lambda x. exists z. c(z) & rank_near(x, lambda y. drink(y), 1, z)", {2}, True),
    ("lambda x. exists z. c(z) & rank_far(x, lambda y. drink(y), 1, z)", {1}, True),
    # gaps: b-d 0.01 m, a-d 0.07 m, b-c 0.14 m
    ("lambda x. exists y. next_rel(x, y) & d(y)", {1, 2}, True),
    ("lambda x. exists y. near_rel(x, y) & c(y)", {2}, True),
    ("lambda x. exists y. exists z. between(x, y, z) & a(y) & c(z)", {2, 4}, True),
])
def test_geometry_decides(lf: str, ids: set[int], decided: bool) -> None:
    got = Grounder(_geo_kb()).evaluate(parse_lf(lf))
    assert set(got.ids) == ids and got.decided is decided, got


def test_thresholds_are_parameters() -> None:
    kb = _geo_kb()
    near_c = parse_lf("lambda x. exists y. near_rel(x, y) & c(y)")
    assert set(Grounder(kb, SpatialConfig(near_m=0.5)).ground(near_c)) == {1, 2, 4, 5}
    with pytest.raises(PipelineError, match="near_m"):
        SpatialConfig(near_m=-1.0)


def test_negation_of_an_undecided_set_stays_undecided(table1_kb: KnowledgeBase) -> None:
    got = Grounder(table1_kb).evaluate(parse_lf(
        "lambda x. drink(x) & not(rank_left(x, lambda y. drink(y), 1))"))
    assert (set(got.certain), set(got.ids)) == ({2, 4}, {1, 2, 4, 6})
    assert got.notes


@pytest.mark.parametrize("lf", [
    "lambda x. exists y. not(left_rel(x, y)) & drink(y)",   # negation about two variables
    "lambda x. rank_left(x, lambda y. drink(y), 0)",
    "lambda x. rank_left(x, drink, 1)",
])
def test_outside_the_fragment_is_an_error(lf: str, table1_kb: KnowledgeBase) -> None:
    with pytest.raises(GroundingError):
        Grounder(table1_kb).ground(parse_lf(lf))
