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

Beyond conjunction (:mod:`pipeline.language.operators`), every construct is an aggregate
over this set semantics, computed as a restriction of one variable or as a computed
relation joined like the six: ``not(A)`` and ``or(A, B)`` about one variable ground ``A``
and ``B`` as sets (complement, union); ``rank_ORDER(x, S, k[, z])`` grounds the set ``S``
and keeps its k-th objects (in the order, or by distance to each ``z``); ``between(x, y,
z)`` is a ternary constraint; ``near_rel``/``next_rel`` are relations computed from the
boxes. :mod:`pipeline.grounding_space` gives their meaning, on geometry (thresholds in
metres, :class:`SpatialConfig`) or on the relation graph. Where the KB cannot decide
(ties, no positions, relations that do not order two objects), grounding is three-valued:
:meth:`Grounder.evaluate` returns a :class:`Grounding` with the objects the LF may denote
(``ids``) and those it certainly denotes (``certain``; negation swaps the two), and notes
that say why they differ; :meth:`Grounder.ground` returns ``ids``.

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
from pipeline.grounding_space import Space, SpatialConfig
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
from pipeline.language.operators import BETWEEN, NEAR, NEXT, NOT, OR, rank_order

__all__ = [
    "FreeVariableError",
    "Grounder",
    "Grounding",
    "GroundingError",
    "SpatialConfig",
    "ground",
    "ground_relation",
]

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
class Grounding:
    """What a logical form denotes in a KB, with what the KB cannot decide.

    ``ids`` are the objects it may denote, ``certain`` those it certainly denotes (equal
    unless a spatial constant was undecided on this KB: "the leftmost drink" on a KB whose
    relations do not order two drinks, "near" on a KB without positions); ``notes`` say
    why, one sentence each."""

    ids: frozenset[int]
    certain: frozenset[int]
    notes: tuple[str, ...] = ()

    @property
    def decided(self) -> bool:
        """The KB decides the set: every possible object is certain."""
        return self.ids == self.certain


@dataclass(frozen=True, slots=True)
class _Query:
    head: tuple[str, ...]
    exist: list[str]
    pinned: dict[str, frozenset[int]]
    unary: list[tuple[str, frozenset[int]]]  # computed restrictions (not, or, ranks)
    atoms: list[_Atom]
    edges: list[tuple[_RelIndex, str, str]]  # computed relations (near, ranks to a reference)
    triples: list[tuple[frozenset[tuple[int, int, int]], tuple[str, str, str]]]


@dataclass(frozen=True, slots=True)
class Grounder:
    """Indexes of one KB (unary predicates, relations by either end) for many queries.

    ``config`` holds the thresholds (metres) of ``near_rel``, ``next_rel``, ``between``
    and the ties of ranks (:class:`pipeline.grounding_space.SpatialConfig`)."""

    kb: KnowledgeBase
    config: SpatialConfig = field(default_factory=SpatialConfig)
    _unary: dict[str, frozenset[int]] = field(default_factory=dict, repr=False)
    _rel: dict[str, _RelIndex] = field(default_factory=dict, repr=False)
    _all: list[frozenset[int]] = field(default_factory=list, repr=False)
    _space: list[Space] = field(default_factory=list, repr=False)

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
        self._space.append(Space(self.kb, self.config))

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
        """Ids of the objects ``lf`` (an entity-typed lambda) may denote (:meth:`evaluate`
        also says which are certain)."""
        return self._eval(self._checked(lf, 1), True, [])

    def evaluate(self, lf: Term) -> Grounding:
        """The :class:`Grounding` of ``lf``: possible and certain objects, and why they
        differ."""
        term = self._checked(lf, 1)
        notes: list[str] = []
        ids = self._eval(term, True, notes)
        certain = self._eval(term, False, notes) & ids
        return Grounding(ids, certain, tuple(dict.fromkeys(notes)) if ids != certain else ())

    def ground_relation(self, lf: Term) -> frozenset[tuple[int, int]]:
        """Pairs ``(a, b)`` that ``lambda x. lambda y. ...`` denotes (e.g. ``g_r``)."""
        q = self._query(self._checked(lf, 2), True, [])
        x, y = q.head
        out: set[tuple[int, int]] = set()
        xs = self._solve(_Query((x,), [*q.exist, y], q.pinned, q.unary, q.atoms, q.edges,
                                q.triples))[0]
        for a in sorted(xs):
            ys = self._solve(_Query((y,), q.exist, {**q.pinned, x: frozenset({a})}, q.unary,
                                    q.atoms, q.edges, q.triples))[0]
            out.update((a, b) for b in ys)
        return frozenset(out)

    def _checked(self, lf: Term, arity: int) -> Term:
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
        head = 0
        t = term
        while isinstance(t, Lambda):
            head += 1
            t = t.body
        if head != arity:
            raise GroundingError(
                f"cannot ground {format_lf(lf)}: expected {arity} lambda variable(s) "
                f"(an entity-typed description such as 'lambda x. drink(x)'), got {head}")
        return term

    def _eval(self, term: Term, upper: bool, notes: list[str]) -> frozenset[int]:
        """The set a canonical one-place lambda denotes: possible (``upper``) or certain."""
        return self._solve(self._query(term, upper, notes))[0]

    def _query(self, term: Term, upper: bool, notes: list[str]) -> _Query:
        lf = term
        head: list[str] = []
        while isinstance(term, Lambda):
            head.append(term.var)
            term = term.body
        exist: list[str] = []
        while isinstance(term, Exists):
            exist.append(term.var)
            term = term.body
        conjuncts = term.conjuncts if isinstance(term, And) else (term,)
        q = _Query(tuple(head), exist, {}, [], [], [], [])
        scope = {*head, *exist}
        for c in conjuncts:
            if not isinstance(c, Pred):
                raise GroundingError(
                    f"cannot ground {format_lf(lf)}: {format_lf(c)} is not a predicate "
                    "(only conjunctions of predicates under lambda and exists are groundable)")
            if c.name in (NOT, OR):
                self._connective(lf, c, q, scope, upper, notes)
                continue
            if rank_order(c.name) is not None:
                self._rank(lf, c, q, upper, notes)
                continue
            args = [self._arg(lf, c, a, q, scope) for a in c.args]
            if c.name == BETWEEN and len(args) == 3:
                certain, possible = self._space[0].between()
                q.triples.append((possible if upper else certain, (args[0], args[1], args[2])))
                continue
            if c.name in (NEAR, NEXT) and len(args) == 2:
                certain_p, possible_p = self._space[0].near("near" if c.name == NEAR else "next")
                if certain_p != possible_p:
                    notes.append("the knowledge base has no positions, so I cannot tell "
                                 "what is near what")
                q.edges.append((_index_pairs(possible_p if upper else certain_p),
                                args[0], args[1]))
                continue
            if len(args) == 2 and c.name not in self._rel:
                raise GroundingError(
                    f"cannot ground {format_lf(lf)}: unknown relation {c.name!r} (expected "
                    f"one of {', '.join(r.predicate for r in Relation)}, {NEAR}, {NEXT})")
            if len(args) > 2:
                raise GroundingError(
                    f"cannot ground {format_lf(lf)}: predicate {c.name} takes {len(args)} "
                    "arguments (categories take one, relations two)")
            q.atoms.append(_Atom(c.name, tuple(args)))
        q.exist.extend(q.pinned)
        return q

    def _arg(self, lf: Term, c: Pred, a: Term, q: _Query, scope: set[str]) -> str:
        if isinstance(a, Var):
            if a.name not in scope:
                raise FreeVariableError(
                    f"cannot ground {format_lf(lf)}: variable {a.name!r} is free")
            return a.name
        if isinstance(a, Const):
            pin = f"\x00c{len(q.pinned)}"
            q.pinned[pin] = self._constant(a.name)
            return pin
        raise GroundingError(
            f"cannot ground {format_lf(lf)}: argument {format_lf(a)} of {c.name} is not "
            "an entity")

    def _connective(self, lf: Term, c: Pred, q: _Query, scope: set[str], upper: bool,
                    notes: list[str]) -> None:
        """``not(A)`` or ``or(A, B, ...)`` about one variable: a computed restriction."""
        used = sorted(set().union(*(free_vars(a) for a in c.args)))
        if len(used) != 1 or used[0] not in scope:
            raise GroundingError(
                f"cannot ground {format_lf(lf)}: {format_lf(c)} must be about exactly one "
                f"variable of its scope (it uses {', '.join(used) or 'none'})")
        v = used[0]
        if c.name == NOT:
            inner = self._eval(canonical(Lambda(v, c.args[0])), not upper, notes)
            q.unary.append((v, self._all[0] - inner))
        else:
            union: frozenset[int] = frozenset()
            for a in c.args:
                union |= self._eval(canonical(Lambda(v, a)), upper, notes)
            q.unary.append((v, union))

    def _rank(self, lf: Term, c: Pred, q: _Query, upper: bool, notes: list[str]) -> None:
        """``rank_ORDER(x, S, k[, z])``: a restriction of x, or a computed relation x-z."""
        order = rank_order(c.name)
        assert order is not None
        with_ref = order in ("near", "far")
        if len(c.args) != (4 if with_ref else 3):
            raise GroundingError(f"cannot ground {format_lf(lf)}: {c.name} takes "
                                 f"{4 if with_ref else 3} arguments")
        x, members, k_arg = c.args[0], c.args[1], c.args[2]
        if not isinstance(members, Lambda) or free_vars(members):
            raise GroundingError(f"cannot ground {format_lf(lf)}: the set of {c.name} must "
                                 "be a closed description (lambda y. ...)")
        if not (isinstance(k_arg, Const) and k_arg.name.isdigit() and int(k_arg.name) >= 1):
            raise GroundingError(f"cannot ground {format_lf(lf)}: the position of {c.name} "
                                 f"must be a number >= 1, not {format_lf(k_arg)}")
        k = int(k_arg.name)
        scope = {*q.head, *q.exist}
        xv = self._arg(lf, c, x, q, scope)
        set_up = self._eval(canonical(members), True, notes)
        set_low = self._eval(canonical(members), False, notes)
        space = self._space[0]

        def positions(ref: int | None) -> frozenset[int]:
            certain_up, possible_up = space.rank(order, set_up, k, ref)
            if upper:
                got = possible_up
                if set_low != set_up:
                    got |= space.rank(order, set_low, k, ref)[1]
            else:
                got = certain_up if set_low == set_up else frozenset()
            if certain_up != possible_up or set_low != set_up:
                notes.append(_rank_note(order, k, space.has_geometry))
            return got

        if not with_ref:
            q.unary.append((xv, positions(None)))
            return
        zv = self._arg(lf, c, c.args[3], q, scope)
        pairs = [(a, r) for r in sorted(self._all[0]) for a in positions(r)]
        q.edges.append((_index_pairs(pairs), xv, zv))

    def _solve(self, q: _Query) -> tuple[frozenset[int], ...]:
        head = q.head
        variables = list(dict.fromkeys([*head, *q.exist, *q.pinned]))
        dom: dict[str, frozenset[int]] = {v: self._all[0] for v in variables}
        for v, s in q.pinned.items():
            dom[v] = s
        for v, s in q.unary:
            dom[v] = dom[v] & s
        edges: list[tuple[_RelIndex, str, str]] = []
        for a in q.atoms:
            if len(a.args) == 1:
                dom[a.args[0]] = dom[a.args[0]] & self.objects_with(a.pred)
            elif a.args[0] == a.args[1]:  # r(v, v): relations are irreflexive in a KB
                dom[a.args[0]] = frozenset(
                    o for o in dom[a.args[0]] if o in self._rel[a.pred].fwd.get(o, ()))
            else:
                edges.append((self._rel[a.pred], a.args[0], a.args[1]))
        for idx, u, v in q.edges:
            if u == v:
                dom[u] = frozenset(o for o in dom[u] if o in idx.fwd.get(o, ()))
            else:
                edges.append((idx, u, v))
        # arc consistency by semi-joins (and supports of triples) until nothing changes
        changed = True
        while changed:
            changed = False
            for idx, u, v in edges:
                nu = _semijoin(dom[u], dom[v], idx.fwd, idx.bwd)
                if nu != dom[u]:
                    dom[u], changed = nu, True
                nv = _semijoin(dom[v], dom[u], idx.bwd, idx.fwd)
                if nv != dom[v]:
                    dom[v], changed = nv, True
            for triples, names in q.triples:
                live = [t for t in triples if all(t[i] in dom[names[i]] for i in range(3))]
                for i, name in enumerate(names):
                    got = frozenset(t[i] for t in live)
                    if got != dom[name]:
                        dom[name], changed = got, True
            if any(not dom[v] for v in variables):
                return tuple(frozenset() for _ in head)
        links = [(u, v) for _, u, v in edges] + [
            link for _, (a, b, c) in q.triples for link in ((a, b), (a, c))]
        if _is_forest(variables, links) and not any(
                len(set(names)) < 3 for _, names in q.triples):
            return tuple(dom[h] for h in head)
        # cyclic query: check every remaining head candidate by backtracking
        assert len(head) == 1
        h = head[0]
        keep = frozenset(a for a in dom[h]
                         if self._extend({h: a}, variables, edges, q.triples, dom))
        return (keep,)

    def _extend(self, assign: dict[str, int], variables: list[str],
                edges: list[tuple[_RelIndex, str, str]],
                triples: list[tuple[frozenset[tuple[int, int, int]], tuple[str, str, str]]],
                dom: Mapping[str, frozenset[int]]) -> bool:
        free = [v for v in variables if v not in assign]
        if not free:
            return all(tuple(assign[n] for n in names) in ts for ts, names in triples)
        v = free[0]
        for cand in sorted(dom[v]):
            ok = True
            for idx, a, b in edges:
                if v not in (a, b):
                    continue
                xa = cand if a == v else assign.get(a)
                xb = cand if b == v else assign.get(b)
                if xa is None or xb is None:
                    continue
                if xb not in idx.fwd.get(xa, ()):
                    ok = False
                    break
            if ok and self._extend({**assign, v: cand}, variables, edges, triples, dom):
                return True
        return False


_ORDER_WORDS = {"left": ("leftmost", "from the left"), "right": ("rightmost", "from the right"),
                "front": ("frontmost", "from the front"), "behind": ("rearmost", "from the back"),
                "above": ("highest", "from the top"), "below": ("lowest", "from the bottom"),
                "near": ("nearest", "nearest"), "far": ("farthest", "farthest")}
_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth",
             "ninth", "tenth")


def _rank_note(order: str, k: int, geometry: bool) -> str:
    """Why a rank is undecided: "the relations I know do not decide which one is the
    leftmost"."""
    most, counted = _ORDER_WORDS[order]
    if k == 1:
        which = most
    else:
        nth = _ORDINALS[k - 1] if k <= len(_ORDINALS) else f"number {k}"
        which = f"{nth} {counted}" if order not in ("near", "far") else f"{nth} {most}"
    source = "the positions I know are tied" if geometry else "the relations I know do not tell"
    return f"{source} which one is the {which}"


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


def _is_forest(variables: list[str], edges: list[tuple[str, str]]) -> bool:
    parent = {v: v for v in variables}

    def find(v: str) -> str:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    seen_pairs: set[frozenset[str]] = set()
    for a, b in edges:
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
