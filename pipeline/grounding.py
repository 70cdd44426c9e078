"""Grounding: the set of KB objects a logical form denotes (the paper's Sect. 3.3).

The recurrence of the paper: ``lambda x. c(x)`` grounds to the objects of category (or
name) ``c``; ``lambda x. lambda y. r(x, y)`` to the pairs of relation ``r``; a conjunction
intersects; an existential projects. :func:`ground` computes it for any LF of the
conjunctive-existential fragment, ``lambda x. exists y... . atom & atom & ...``:

- a unary predicate ``p(v)`` holds for the objects with ``p`` among their categories or
  whose name is ``p`` after :func:`~pipeline.language.terms.predicate_name` (``ice_tea``
  for "ice tea"); ``object`` and ``thing`` hold for every object; a predicate nothing
  has grounds to the empty set;
- a binary predicate is one of the six ``*_rel`` relations (``left_rel(x, y)``: x is to
  the left of y, from the robot's point of view);
- an argument may be an entity constant: an object id (``left_rel(x, 3)``) or an object
  name (``left_rel(x, "ice tea")``).

Evaluation is a conjunctive query over the KB: every variable gets the intersection of
its unary predicates as candidates, then semi-joins along the relation atoms (through
per-relation indexes by first and second object) shrink the candidate sets to a fixpoint.
When the query's variables form a tree (every LF the grammar builds) this is exact and
costs time linear in the index entries touched, never the product of candidate sets;
queries with cycles are finished by a backtracking check of the remaining candidates.

A variable no binder binds is an error (:class:`FreeVariableError`), not the empty set.

Build a :class:`Grounder` once per KB to ground many queries against the same indexes;
its bound method ``Grounder(kb).ground`` is a :data:`pipeline.dialogue.GroundFn`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import (
    And,
    Const,
    Exists,
    Lambda,
    LanguageError,
    Pred,
    Term,
    Var,
    canonical,
    format_lf,
    free_vars,
    predicate_name,
)

__all__ = ["FreeVariableError", "Grounder", "GroundingError", "ground", "ground_relation"]

_ALL = frozenset({"object", "thing", "objects", "things", "item", "entity"})


class GroundingError(PipelineError):
    """A logical form outside the groundable fragment (names the LF and the reason)."""


class FreeVariableError(GroundingError):
    """A logical form has a variable no binder binds (``y`` in ``lambda x. left_rel(x, y)``):
    it denotes no set of objects. Bind it (``exists y.``) or quote an object name."""


@dataclass(frozen=True, slots=True)
class _RelIndex:
    fwd: Mapping[int, frozenset[int]]  # x -> {y : r(x, y)}
    bwd: Mapping[int, frozenset[int]]  # y -> {x : r(x, y)}


def _index_pairs(pairs: Iterable[tuple[int, int]]) -> _RelIndex:
    fwd: dict[int, set[int]] = {}
    bwd: dict[int, set[int]] = {}
    for x, y in pairs:
        fwd.setdefault(x, set()).add(y)
        bwd.setdefault(y, set()).add(x)
    return _RelIndex(MappingProxyType({k: frozenset(v) for k, v in fwd.items()}),
                     MappingProxyType({k: frozenset(v) for k, v in bwd.items()}))


@dataclass(frozen=True, slots=True)
class _Atom:
    pred: str
    args: tuple[str, ...]  # variable names (constants become pinned variables)


@dataclass(frozen=True, slots=True)
class Grounder:
    """Indexes of one KB (unary predicates, relations by either end) for many queries."""

    kb: KnowledgeBase
    _unary: dict[str, frozenset[int]] = field(default_factory=dict, repr=False)
    _rel: dict[str, _RelIndex] = field(default_factory=dict, repr=False)
    _all: list[frozenset[int]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        unary: dict[str, set[int]] = {}
        for o in self.kb.objects:
            for c in o.categories:
                unary.setdefault(c, set()).add(o.id)
                with contextlib.suppress(LanguageError):
                    unary.setdefault(predicate_name(c), set()).add(o.id)
            with contextlib.suppress(LanguageError):
                unary.setdefault(predicate_name(o.name), set()).add(o.id)
        self._unary.update({k: frozenset(v) for k, v in unary.items()})
        self._all.append(frozenset(self.kb.ids))
        for r in Relation:
            self._rel[r.predicate] = _index_pairs(self.kb.pairs(r))

    # ------------------------------------------------------------------ lookups
    def objects_with(self, predicate: str) -> frozenset[int]:
        """The paper's ``g_c``: objects of category or name ``predicate``."""
        if predicate in _ALL:
            return self._all[0]
        return self._unary.get(predicate, frozenset())

    def _constant(self, name: str) -> frozenset[int]:
        text = name.strip()
        if text.lstrip("-").isdigit():
            oid = int(text)
            return frozenset({oid}) if oid in self._all[0] else frozenset()
        try:
            pred = predicate_name(text)
        except LanguageError:
            return frozenset()
        return frozenset(o.id for o in self.kb.objects if predicate_name(o.name) == pred)

    # ------------------------------------------------------------------ grounding
    def ground(self, lf: Term) -> frozenset[int]:
        """Ids of the objects ``lf`` (an entity-typed lambda) denotes."""
        head, atoms, exist, pinned = self._query(lf, arity=1)
        return self._solve(head, atoms, exist, pinned)[0]

    def ground_relation(self, lf: Term) -> frozenset[tuple[int, int]]:
        """Pairs ``(a, b)`` that ``lambda x. lambda y. ...`` denotes (e.g. ``g_r``)."""
        head, atoms, exist, pinned = self._query(lf, arity=2)
        x, y = head
        out: set[tuple[int, int]] = set()
        xs = self._solve((x,), atoms, [*exist, y], pinned)[0]
        for a in sorted(xs):
            ys = self._solve((y,), atoms, exist, {**pinned, x: frozenset({a})})[0]
            out.update((a, b) for b in ys)
        return frozenset(out)

    def _query(self, lf: Term, arity: int
               ) -> tuple[tuple[str, ...], list[_Atom], list[str], dict[str, frozenset[int]]]:
        free = sorted(free_vars(lf))
        if free:
            raise FreeVariableError(
                f"cannot ground {format_lf(lf)}: free variable{'s' if len(free) > 1 else ''} "
                f"{', '.join(free)} (bind {'them' if len(free) > 1 else 'it'} with 'exists' "
                f"or 'lambda', or write an object as 3 or \"ice tea\")")
        try:
            term = canonical(lf)
        except LanguageError as err:
            raise GroundingError(f"cannot ground {format_lf(lf)}: {err}") from err
        head: list[str] = []
        while isinstance(term, Lambda):
            head.append(term.var)
            term = term.body
        if len(head) != arity:
            raise GroundingError(
                f"cannot ground {format_lf(lf)}: expected {arity} lambda variable(s) "
                f"(an entity-typed description such as 'lambda x. drink(x)'), got {len(head)}")
        exist: list[str] = []
        while isinstance(term, Exists):
            exist.append(term.var)
            term = term.body
        conjuncts = term.conjuncts if isinstance(term, And) else (term,)
        atoms: list[_Atom] = []
        pinned: dict[str, frozenset[int]] = {}
        for c in conjuncts:
            if not isinstance(c, Pred):
                raise GroundingError(
                    f"cannot ground {format_lf(lf)}: {format_lf(c)} is not a predicate "
                    "(only conjunctions of predicates under lambda and exists are groundable)")
            args: list[str] = []
            for a in c.args:
                if isinstance(a, Var):
                    if a.name not in head and a.name not in exist:
                        raise FreeVariableError(
                            f"cannot ground {format_lf(lf)}: variable {a.name!r} is free")
                    args.append(a.name)
                elif isinstance(a, Const):
                    pin = f"\x00c{len(pinned)}"
                    pinned[pin] = self._constant(a.name)
                    args.append(pin)
                else:
                    raise GroundingError(
                        f"cannot ground {format_lf(lf)}: argument {format_lf(a)} of "
                        f"{c.name} is not an entity")
            if len(args) == 2 and c.name not in self._rel:
                raise GroundingError(
                    f"cannot ground {format_lf(lf)}: unknown relation {c.name!r} (expected "
                    f"one of {', '.join(r.predicate for r in Relation)})")
            if len(args) > 2:
                raise GroundingError(
                    f"cannot ground {format_lf(lf)}: predicate {c.name} takes {len(args)} "
                    "arguments (categories take one, relations two)")
            atoms.append(_Atom(c.name, tuple(args)))
        return tuple(head), atoms, exist + list(pinned), pinned

    def _solve(self, head: tuple[str, ...], atoms: list[_Atom], exist: list[str],
               pinned: Mapping[str, frozenset[int]]) -> tuple[frozenset[int], ...]:
        variables = list(dict.fromkeys([*head, *exist, *pinned]))
        dom: dict[str, frozenset[int]] = {v: self._all[0] for v in variables}
        for v, s in pinned.items():
            dom[v] = s
        edges: list[tuple[str, str, str]] = []
        for a in atoms:
            if len(a.args) == 1:
                dom[a.args[0]] = dom[a.args[0]] & self.objects_with(a.pred)
            elif a.args[0] == a.args[1]:  # r(v, v): relations are irreflexive in a KB
                dom[a.args[0]] = frozenset(
                    o for o in dom[a.args[0]] if o in self._rel[a.pred].fwd.get(o, ()))
            else:
                edges.append((a.pred, a.args[0], a.args[1]))
        # arc consistency by semi-joins until nothing changes
        changed = True
        while changed:
            changed = False
            for pred, u, v in edges:
                idx = self._rel[pred]
                nu = _semijoin(dom[u], dom[v], idx.fwd, idx.bwd)
                if nu != dom[u]:
                    dom[u], changed = nu, True
                nv = _semijoin(dom[v], dom[u], idx.bwd, idx.fwd)
                if nv != dom[v]:
                    dom[v], changed = nv, True
            if any(not dom[v] for v in variables):
                return tuple(frozenset() for _ in head)
        if _is_forest(variables, edges):
            return tuple(dom[h] for h in head)
        # cyclic query: check every remaining head candidate by backtracking
        assert len(head) == 1
        h = head[0]
        keep = frozenset(a for a in dom[h] if self._extend({h: a}, variables, edges, dom))
        return (keep,)

    def _extend(self, assign: dict[str, int], variables: list[str],
                edges: list[tuple[str, str, str]], dom: Mapping[str, frozenset[int]]) -> bool:
        free = [v for v in variables if v not in assign]
        if not free:
            return True
        v = free[0]
        for cand in sorted(dom[v]):
            ok = True
            for pred, a, b in edges:
                if v not in (a, b):
                    continue
                xa = cand if a == v else assign.get(a)
                xb = cand if b == v else assign.get(b)
                if xa is None or xb is None:
                    continue
                if xb not in self._rel[pred].fwd.get(xa, ()):
                    ok = False
                    break
            if ok and self._extend({**assign, v: cand}, variables, edges, dom):
                return True
        return False


def _semijoin(left: frozenset[int], right: frozenset[int],
              out_of: Mapping[int, frozenset[int]], into: Mapping[int, frozenset[int]]
              ) -> frozenset[int]:
    """``{a in left : exists b in right with (a, b) in the relation}``, from the cheaper side."""
    if len(left) <= len(right):
        return frozenset(a for a in left if not out_of.get(a, frozenset()).isdisjoint(right))
    hits: set[int] = set()
    for b in right:
        hits.update(into.get(b, ()))
    return left & hits


def _is_forest(variables: list[str], edges: list[tuple[str, str, str]]) -> bool:
    parent = {v: v for v in variables}

    def find(v: str) -> str:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    seen_pairs: set[frozenset[str]] = set()
    for _, a, b in edges:
        pair = frozenset((a, b))
        if pair in seen_pairs:
            return False  # two atoms on the same pair constrain jointly
        seen_pairs.add(pair)
        ra, rb = find(a), find(b)
        if ra == rb:
            return False
        parent[ra] = rb
    return True


def ground(lf: Term, kb: KnowledgeBase) -> frozenset[int]:
    """The ids of the objects of ``kb`` that ``lf`` (``lambda x. ...``) denotes."""
    return Grounder(kb).ground(lf)


def ground_relation(lf: Term, kb: KnowledgeBase) -> frozenset[tuple[int, int]]:
    """The pairs that a two-place ``lambda x. lambda y. ...`` denotes in ``kb``."""
    return Grounder(kb).ground_relation(lf)
