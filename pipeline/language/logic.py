"""Typed lambda-calculus logical forms (LFs): terms, beta reduction, equality, text form.

Terms
-----
``Var(name)``           a variable (entity- or function-typed, bound by a binder);
``Const(name)``         an entity constant (an object id ``3`` or a name ``"ice tea"``);
``Pred(name, args)``    a predicate constant applied to entity arguments: ``drink(x)``,
                        ``left_rel(x, y)``; truth-valued;
``And(conjuncts)``      n-ary conjunction (never nested, never fewer than two conjuncts
                        once built with :func:`conj`);
``Exists(var, body)``   existential quantification over entities;
``Lambda(var, body)``   abstraction; ``App(fn, arg)`` application (``f(y)`` where ``f`` is
                        a bound variable, or ``(lambda x. drink(x))(a)``).

Types are ``e`` (entities), ``t`` (truth values) and functions ``<a,b>``;
:func:`type_of` infers them (predicates take entities and give truth values).

Text form (ASCII, the format of logical forms in datasets)
-----------------------------------------------------------
::

    lambda x. exists y. drink(x) & left_rel(x, y) & food(y)

- binders: ``lambda v.`` (also ``\\v.`` or ``λv.``) and ``exists v.`` (also ``∃v.``); a
  binder's body extends as far right as possible, so ``&`` binds tighter than binders;
- conjunction: ``&`` (also ``∧``); parentheses group;
- ``name(a, b)``: if ``name`` is a variable bound by an enclosing binder this is the
  application ``((name a) b)``, otherwise it is the predicate ``name`` on ``a, b``;
- an argument that is not a bound variable is an entity constant: an identifier, an
  integer (object id) or a double-quoted string (``"ice tea"``);
- ``(term)(arg)`` applies any term.

:func:`format_lf` prints this syntax and ``parse_lf(format_lf(t)) == t`` for every closed
term (a free variable prints as its bare name and would read back as a constant).

Equality
--------
``==`` on terms is syntactic. :func:`alpha_equal` is equality after beta reduction and
up to renaming of bound variables. :func:`canonical` additionally flattens conjunctions,
moves existentials to the front of their lambda body (prenex form), drops duplicate
conjuncts and vacuous quantifiers and orders conjuncts deterministically, so
``drink(x) & food(y)`` and ``food(y) & drink(x)`` have the same canonical form.
:func:`lf_equal` (canonical equality) is the equality used for exact-match accuracy:
it holds exactly when two LFs of the conjunctive-existential fragment denote the same
query for every knowledge base (up to the rare symmetric graph patterns the ordering
heuristic cannot tell apart).

Predicate names follow the grounding conventions of :mod:`pipeline.grounding`: relation
predicates are ``front_rel behind_rel left_rel right_rel above_rel below_rel``; every
other unary predicate names a KB category or an object name normalised by
:func:`predicate_name` (``"ice tea"`` -> ``ice_tea``).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import TypeAlias

from pipeline.language.errors import LanguageError

__all__ = [
    "And",
    "App",
    "Const",
    "Exists",
    "FnType",
    "Lambda",
    "Pred",
    "Term",
    "Type",
    "Var",
    "alpha_equal",
    "alpha_normal",
    "beta_reduce",
    "binder_types",
    "canonical",
    "children",
    "conj",
    "format_lf",
    "free_vars",
    "lf_equal",
    "parse_lf",
    "predicate_name",
    "predicates",
    "substitute",
    "type_of",
]


# ---------------------------------------------------------------------------- terms
class _Printed:
    """Terms print in the ASCII syntax of :func:`format_lf`."""

    __slots__ = ()

    def __str__(self) -> str:
        return format_lf(self)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class Var(_Printed):
    name: str


@dataclass(frozen=True, slots=True)
class Const(_Printed):
    name: str


@dataclass(frozen=True, slots=True)
class Pred(_Printed):
    name: str
    args: tuple[Term, ...]


@dataclass(frozen=True, slots=True)
class And(_Printed):
    conjuncts: tuple[Term, ...]


@dataclass(frozen=True, slots=True)
class Exists(_Printed):
    var: str
    body: Term


@dataclass(frozen=True, slots=True)
class Lambda(_Printed):
    var: str
    body: Term


@dataclass(frozen=True, slots=True)
class App(_Printed):
    fn: Term
    arg: Term


Term: TypeAlias = Var | Const | Pred | And | Exists | Lambda | App


def conj(parts: Iterable[Term]) -> Term:
    """The conjunction of ``parts``, flattened; a single part is returned as it is."""
    flat: list[Term] = []
    for p in parts:
        if isinstance(p, And):
            flat.extend(p.conjuncts)
        else:
            flat.append(p)
    if not flat:
        raise LanguageError("a conjunction needs at least one conjunct")
    return flat[0] if len(flat) == 1 else And(tuple(flat))


def predicate_name(text: str) -> str:
    """A KB category or object name as a predicate: ``"Ice Tea"`` -> ``ice_tea``."""
    name = re.sub(r"[^0-9a-z]+", "_", text.strip().lower()).strip("_")
    if not name:
        raise LanguageError(f"{text!r} cannot be a predicate name (no letters or digits)")
    if name[0].isdigit():
        name = "n" + name
    return name


# ---------------------------------------------------------------------------- variables
def free_vars(term: Term) -> frozenset[str]:
    """The names of the variables of ``term`` not bound by a binder inside it."""
    if isinstance(term, Var):
        return frozenset((term.name,))
    if isinstance(term, Const):
        return frozenset()
    if isinstance(term, Pred):
        return frozenset().union(*(free_vars(a) for a in term.args))
    if isinstance(term, And):
        return frozenset().union(*(free_vars(c) for c in term.conjuncts))
    if isinstance(term, Exists | Lambda):
        return free_vars(term.body) - {term.var}
    return free_vars(term.fn) | free_vars(term.arg)


def _all_names(term: Term, out: set[str]) -> None:
    if isinstance(term, Var):
        out.add(term.name)
    elif isinstance(term, Pred):
        for a in term.args:
            _all_names(a, out)
    elif isinstance(term, And):
        for c in term.conjuncts:
            _all_names(c, out)
    elif isinstance(term, Exists | Lambda):
        out.add(term.var)
        _all_names(term.body, out)
    elif isinstance(term, App):
        _all_names(term.fn, out)
        _all_names(term.arg, out)


def _fresh(base: str, avoid: set[str] | frozenset[str]) -> str:
    stem = base.rstrip("0123456789") or "v"
    i = 1
    while f"{stem}{i}" in avoid:
        i += 1
    return f"{stem}{i}"


def substitute(term: Term, name: str, value: Term) -> Term:
    """``term`` with the free occurrences of variable ``name`` replaced by ``value``.

    Capture-avoiding: a binder whose variable is free in ``value`` is renamed.
    """
    fv = free_vars(value)
    return _subst(term, name, value, fv)


def _subst(term: Term, name: str, value: Term, fv: frozenset[str]) -> Term:
    if isinstance(term, Var):
        return value if term.name == name else term
    if isinstance(term, Const):
        return term
    if isinstance(term, Pred):
        return Pred(term.name, tuple(_subst(a, name, value, fv) for a in term.args))
    if isinstance(term, And):
        return And(tuple(_subst(c, name, value, fv) for c in term.conjuncts))
    if isinstance(term, App):
        return App(_subst(term.fn, name, value, fv), _subst(term.arg, name, value, fv))
    # binders
    if term.var == name:
        return term
    var, body = term.var, term.body
    if var in fv:
        if name not in free_vars(body):
            return term
        avoid: set[str] = set(fv)
        _all_names(body, avoid)
        avoid.add(name)
        new = _fresh(var, avoid)
        body = _subst(body, var, Var(new), frozenset((new,)))
        var = new
    body = _subst(body, name, value, fv)
    return Lambda(var, body) if isinstance(term, Lambda) else Exists(var, body)


# ---------------------------------------------------------------------------- reduction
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


# ---------------------------------------------------------------------------- equality
_NAMES = ("x", "y", "z", "w", "v", "u")


def _canon_name(i: int) -> str:
    return _NAMES[i] if i < len(_NAMES) else f"x{i}"


def _rename_bound(term: Term) -> Term:
    """Bound variables renamed x, y, z, ... in pre-order of their binders."""
    counter = [0]
    free = free_vars(term)

    def next_name() -> str:
        while True:
            name = _canon_name(counter[0])
            counter[0] += 1
            if name not in free:
                return name

    def go(t: Term, env: dict[str, str]) -> Term:
        if isinstance(t, Var):
            return Var(env.get(t.name, t.name))
        if isinstance(t, Const):
            return t
        if isinstance(t, Pred):
            return Pred(t.name, tuple(go(a, env) for a in t.args))
        if isinstance(t, And):
            return And(tuple(go(c, env) for c in t.conjuncts))
        if isinstance(t, App):
            return App(go(t.fn, env), go(t.arg, env))
        new = next_name()
        body = go(t.body, {**env, t.var: new})
        return Lambda(new, body) if isinstance(t, Lambda) else Exists(new, body)

    return go(term, {})


def alpha_normal(term: Term) -> Term:
    """``term`` with bound variables renamed x, y, z, ... in binder order (no reduction)."""
    return _rename_bound(term)


def alpha_equal(a: Term, b: Term) -> bool:
    """Equal after beta reduction, up to renaming of bound variables (conjunct order counts)."""
    return _rename_bound(beta_reduce(a)) == _rename_bound(beta_reduce(b))


def _prenex(term: Term, avoid: set[str]) -> Term:
    """Flatten, pull existentials out of conjunctions, drop vacuous ones and duplicates."""
    if isinstance(term, Var | Const | Pred):
        return term
    if isinstance(term, Lambda):
        return Lambda(term.var, _prenex(term.body, avoid))
    if isinstance(term, App):
        return App(_prenex(term.fn, avoid), _prenex(term.arg, avoid))
    if isinstance(term, Exists):
        body = _prenex(term.body, avoid)
        if term.var not in free_vars(body):
            return body
        return Exists(term.var, body)
    # And: lift every existential prefix of every conjunct, renaming apart
    binders: list[str] = []
    atoms: list[Term] = []
    outer_free = free_vars(term)
    for c in term.conjuncts:
        c = _prenex(c, avoid)
        while isinstance(c, Exists):
            var, body = c.var, c.body
            if var in outer_free or var in binders or var in avoid:
                new = _fresh(var, avoid | outer_free | set(binders))
                body = substitute(body, var, Var(new))
                var = new
            avoid.add(var)
            binders.append(var)
            c = body
        if isinstance(c, And):
            atoms.extend(c.conjuncts)
        else:
            atoms.append(c)
    seen: set[Term] = set()
    unique: list[Term] = []
    for a in atoms:
        key = _rename_bound(a)  # alpha-equivalent duplicates count as duplicates
        if key not in seen:
            seen.add(key)
            unique.append(a)
    out: Term = conj(unique)
    for var in reversed(binders):
        out = Exists(var, out)
    return out


def _var_key(t: Term, order: dict[str, int]) -> tuple[int, ...]:
    idx: list[int] = []

    def go(u: Term) -> None:
        if isinstance(u, Var):
            idx.append(order.get(u.name, 1_000_000))
        elif isinstance(u, Pred):
            for a in u.args:
                go(a)
        elif isinstance(u, And):
            for c in u.conjuncts:
                go(c)
        elif isinstance(u, App):
            go(u.fn)
            go(u.arg)
        elif isinstance(u, Exists | Lambda):
            go(u.body)

    go(t)
    return tuple(sorted(set(idx)))


def _skeleton(t: Term, order: dict[str, int]) -> str:
    """The text of ``t`` with unordered variables blanked (a sort key)."""
    if isinstance(t, Var):
        return str(order[t.name]) if t.name in order else "_"
    if isinstance(t, Const):
        return format_lf(t)
    if isinstance(t, Pred):
        return t.name + "(" + ",".join(_skeleton(a, order) for a in t.args) + ")"
    if isinstance(t, And):
        return "&(" + ",".join(sorted(_skeleton(c, order) for c in t.conjuncts)) + ")"
    if isinstance(t, App):
        return "@(" + _skeleton(t.fn, order) + "," + _skeleton(t.arg, order) + ")"
    tag = "L" if isinstance(t, Lambda) else "E"
    return tag + "." + _skeleton(t.body, order)


def _order_conjuncts(term: Term, order: dict[str, int]) -> Term:
    """Sort every conjunction by (variables used, shape) and the existential prefixes."""
    if isinstance(term, Var | Const | Pred):
        return term
    if isinstance(term, App):
        return App(_order_conjuncts(term.fn, order), _order_conjuncts(term.arg, order))
    if isinstance(term, Lambda):
        return Lambda(term.var, _order_conjuncts(term.body, order))
    if isinstance(term, Exists):
        prefix: list[str] = []
        body: Term = term
        while isinstance(body, Exists):
            prefix.append(body.var)
            body = body.body
        body = _order_conjuncts(body, order)
        prefix.sort(key=lambda v: (order.get(v, 1_000_000), v))
        for var in reversed(prefix):
            body = Exists(var, body)
        return body
    parts = [_order_conjuncts(c, order) for c in term.conjuncts]
    parts.sort(key=lambda c: (_var_key(c, order), _skeleton(c, order)))
    return And(tuple(parts))


def children(term: Term) -> tuple[Term, ...]:
    """The immediate subterms of ``term``, left to right (binders: their body)."""
    if isinstance(term, Pred):
        return term.args
    if isinstance(term, And):
        return term.conjuncts
    if isinstance(term, App):
        return (term.fn, term.arg)
    if isinstance(term, Exists | Lambda):
        return (term.body,)
    return ()


def _first_occurrence(term: Term) -> dict[str, int]:
    """Bound variables numbered by first occurrence (lambdas in binder order first)."""
    order: dict[str, int] = {}

    def bind(t: Term) -> None:
        if isinstance(t, Lambda):
            order.setdefault(t.var, len(order))
            bind(t.body)

    def use(t: Term, bound: frozenset[str]) -> None:
        if isinstance(t, Var):
            if t.name in bound:
                order.setdefault(t.name, len(order))
        elif isinstance(t, Exists | Lambda):
            use(t.body, bound | {t.var})
        else:
            for c in children(t):
                use(c, bound)

    bind(term)
    use(term, frozenset())

    def rest(t: Term) -> None:  # vacuous or unreached binders
        if isinstance(t, Exists | Lambda):
            order.setdefault(t.var, len(order))
        for c in children(t):
            rest(c)

    rest(term)
    return order


def _rename_by(term: Term, order: dict[str, int]) -> Term:
    free = free_vars(term)
    names: dict[str, str] = {}
    used: set[str] = set(free)
    for var, _ in sorted(order.items(), key=lambda kv: kv[1]):
        i = len(names)
        name = _canon_name(i)
        while name in used:
            i += 1
            name = f"x{i}"
        names[var] = name
        used.add(name)

    def go(t: Term, env: dict[str, str]) -> Term:
        if isinstance(t, Var):
            return Var(env.get(t.name, t.name))
        if isinstance(t, Const):
            return t
        if isinstance(t, Pred):
            return Pred(t.name, tuple(go(a, env) for a in t.args))
        if isinstance(t, And):
            return And(tuple(go(c, env) for c in t.conjuncts))
        if isinstance(t, App):
            return App(go(t.fn, env), go(t.arg, env))
        new = names.get(t.var, t.var)
        body = go(t.body, {**env, t.var: new})
        return Lambda(new, body) if isinstance(t, Lambda) else Exists(new, body)

    return go(term, {})


def _unique_binders(term: Term) -> Term:
    """Rename every binder to a distinct placeholder so that renaming maps are total."""
    counter = [0]
    free = free_vars(term)

    def go(t: Term, env: dict[str, str]) -> Term:
        if isinstance(t, Var):
            return Var(env.get(t.name, t.name))
        if isinstance(t, Const):
            return t
        if isinstance(t, Pred):
            return Pred(t.name, tuple(go(a, env) for a in t.args))
        if isinstance(t, And):
            return And(tuple(go(c, env) for c in t.conjuncts))
        if isinstance(t, App):
            return App(go(t.fn, env), go(t.arg, env))
        counter[0] += 1
        new = f"_b{counter[0]}"
        while new in free:
            counter[0] += 1
            new = f"_b{counter[0]}"
        body = go(t.body, {**env, t.var: new})
        return Lambda(new, body) if isinstance(t, Lambda) else Exists(new, body)

    return go(term, {})


def canonical(term: Term) -> Term:
    """The canonical form used for exact-match comparison (see the module docstring).

    After beta reduction and prenexing, the variables of the leading lambdas are numbered
    first; then, repeatedly, conjunctions are sorted with the still unnumbered variables
    blanked and the first unnumbered variable in the sorted term gets the next number.
    The numbering thus depends on the predicates and their connections, not on the
    order or the names the input used.
    """
    t = _unique_binders(beta_reduce(term))
    for _ in range(8):  # dropping duplicates can expose a redex in ill-typed terms
        t2 = _unique_binders(beta_reduce(_prenex(t, set())))
        if t2 == t:
            break
        t = t2
    order: dict[str, int] = {}
    head: Term = t
    while isinstance(head, Lambda):
        order[head.var] = len(order)
        head = head.body
    binders = _first_occurrence(t)
    for _ in range(len(binders) + 1):
        t = _order_conjuncts(t, order)
        missing = [v for v in _first_occurrence(t) if v not in order]
        if not missing:
            break
        order[missing[0]] = len(order)
    return _rename_by(t, order)


def lf_equal(a: Term, b: Term) -> bool:
    """Canonical equality: the equality of exact-match accuracy."""
    return canonical(a) == canonical(b)


def predicates(term: Term) -> Iterator[Pred]:
    """Every predicate application in ``term`` (pre-order)."""
    if isinstance(term, Pred):
        yield term
        for a in term.args:
            yield from predicates(a)
    elif isinstance(term, And):
        for c in term.conjuncts:
            yield from predicates(c)
    elif isinstance(term, Exists | Lambda):
        yield from predicates(term.body)
    elif isinstance(term, App):
        yield from predicates(term.fn)
        yield from predicates(term.arg)


# ---------------------------------------------------------------------------- types
@dataclass(frozen=True, slots=True)
class FnType:
    arg: Type
    result: Type

    def __str__(self) -> str:
        return f"<{self.arg},{self.result}>"


@dataclass(frozen=True, slots=True)
class _TVar:
    id: int

    def __str__(self) -> str:
        return f"?{self.id}"


Type: TypeAlias = str | FnType | _TVar  # "e", "t", functions; _TVar only while inferring


def type_of(term: Term) -> Type:
    """The type of ``term``: ``"e"``, ``"t"`` or a :class:`FnType` (see :func:`_infer`)."""
    return _infer(term)[0]


def binder_types(term: Term) -> dict[str, Type]:
    """The inferred type of each binder's variable, by name (for terms whose binders have
    distinct names, e.g. after :func:`alpha_normal`). Raises like :func:`type_of`."""
    return _infer(term)[1]


def _infer(term: Term) -> tuple[Type, dict[str, Type]]:
    """The type of ``term``: ``"e"``, ``"t"`` or a :class:`FnType`.

    Predicate arguments are entities and predicates are truth-valued; conjuncts and
    quantifier bodies are truth values; existentials range over entities. Variables whose
    type nothing constrains default to ``e``. Raises :class:`LanguageError` when the term
    is ill-typed (``drink(x) & x``, ``drink(lambda y. food(y))``).
    """
    subst: dict[int, Type] = {}
    counter = [0]

    def new() -> _TVar:
        counter[0] += 1
        return _TVar(counter[0])

    def walk(t: Type) -> Type:
        while isinstance(t, _TVar) and t.id in subst:
            t = subst[t.id]
        return t

    def occurs(v: _TVar, t: Type) -> bool:
        t = walk(t)
        if t == v:
            return True
        return isinstance(t, FnType) and (occurs(v, t.arg) or occurs(v, t.result))

    def unify(a: Type, b: Type, where: Term) -> None:
        a, b = walk(a), walk(b)
        if a == b:
            return
        if isinstance(a, _TVar):
            if occurs(a, b):
                raise LanguageError(f"ill-typed logical form (infinite type) at {format_lf(where)}")
            subst[a.id] = b
            return
        if isinstance(b, _TVar):
            unify(b, a, where)
            return
        if isinstance(a, FnType) and isinstance(b, FnType):
            unify(a.arg, b.arg, where)
            unify(a.result, b.result, where)
            return
        raise LanguageError(
            f"ill-typed logical form: {format_lf(where)} is used as {_show(b, walk)} "
            f"but is {_show(a, walk)}")

    free: dict[str, Type] = {}
    binders: dict[str, Type] = {}

    def infer(t: Term, env: dict[str, Type]) -> Type:
        if isinstance(t, Var):
            if t.name in env:
                return env[t.name]
            return free.setdefault(t.name, new())
        if isinstance(t, Const):
            return "e"
        if isinstance(t, Pred):
            for a in t.args:
                unify(infer(a, env), "e", a)
            return "t"
        if isinstance(t, And):
            for c in t.conjuncts:
                unify(infer(c, env), "t", c)
            return "t"
        if isinstance(t, Exists):
            binders[t.var] = "e"
            unify(infer(t.body, {**env, t.var: "e"}), "t", t.body)
            return "t"
        if isinstance(t, Lambda):
            v = new()
            binders[t.var] = v
            body = infer(t.body, {**env, t.var: v})
            return FnType(v, body)
        fn = infer(t.fn, env)
        arg = infer(t.arg, env)
        res = new()
        unify(fn, FnType(arg, res), t.fn)
        return res

    result = infer(term, {})

    def resolve(t: Type) -> Type:
        t = walk(t)
        if isinstance(t, _TVar):
            return "e"
        if isinstance(t, FnType):
            return FnType(resolve(t.arg), resolve(t.result))
        return t

    return resolve(result), {k: resolve(v) for k, v in binders.items()}


def _show(t: Type, walk: Callable[[Type], Type]) -> str:
    t = walk(t)
    if isinstance(t, FnType):
        return f"<{_show(t.arg, walk)},{_show(t.result, walk)}>"
    return "?" if isinstance(t, _TVar) else str(t)


# ---------------------------------------------------------------------------- printing
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_KEYWORDS = frozenset({"lambda", "exists"})


def _const_text(name: str) -> str:
    if (_IDENT.match(name) and name not in _KEYWORDS) or re.fullmatch(r"-?[0-9]+", name):
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def format_lf(term: Term) -> str:
    """The documented ASCII text of ``term`` (see the module docstring)."""
    return _fmt(term, frozenset(), top=True)


def _fmt(term: Term, bound: frozenset[str], top: bool = False) -> str:
    if isinstance(term, Var):
        return term.name
    if isinstance(term, Const):
        text = _const_text(term.name)
        # a constant spelled like a bound variable must be quoted to read back as constant
        return f'"{term.name}"' if term.name in bound else text
    if isinstance(term, Pred):
        return f"{term.name}(" + ", ".join(_fmt(a, bound, True) for a in term.args) + ")"
    if isinstance(term, And):
        text = " & ".join(
            _fmt(c, bound, not isinstance(c, Lambda | Exists | And)) for c in term.conjuncts)
        return text if top else f"({text})"
    if isinstance(term, Lambda | Exists):
        kw = "lambda" if isinstance(term, Lambda) else "exists"
        text = f"{kw} {term.var}. {_fmt(term.body, bound | {term.var}, top=True)}"
        return text if top else f"({text})"
    # App: collect curried arguments, print them one parenthesised group each
    args: list[Term] = []
    fn: Term = term
    while isinstance(fn, App):
        args.append(fn.arg)
        fn = fn.fn
    args.reverse()
    head = fn.name if isinstance(fn, Var) else f"({_fmt(fn, bound, top=True)})"
    return head + "".join(f"({_fmt(a, bound, True)})" for a in args)


# ---------------------------------------------------------------------------- parsing
_TOKEN = re.compile(
    r"""\s*(?:
        (?P<str>"(?:[^"\\]|\\.)*")
      | (?P<num>-?[0-9]+)
      | (?P<id>[A-Za-z_][A-Za-z0-9_]*)
      | (?P<sym>λ|∃|∧|\\|[().,&])
    )""", re.VERBOSE)

_MAX_LF_CHARS = 100_000
_MAX_DEPTH = 200


class _Reader:
    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens: list[tuple[str, str, int]] = []
        pos = 0
        while pos < len(text):
            if text[pos].isspace():
                pos += 1
                continue
            m = _TOKEN.match(text, pos)
            if m is None or m.end() == pos:
                raise LanguageError(
                    f"logical form {self._short()}: unexpected character {text[pos]!r} at {pos}")
            kind = m.lastgroup or "sym"
            self.tokens.append((kind, m.group(kind), m.start(kind)))
            pos = m.end()
        self.i = 0
        self.depth = 0

    def _short(self) -> str:
        t = self.text
        return repr(t if len(t) <= 60 else t[:57] + "...")

    def error(self, what: str) -> LanguageError:
        if self.i < len(self.tokens):
            _, tok, pos = self.tokens[self.i]
            return LanguageError(
                f"logical form {self._short()}: {what} at {pos} (found {tok!r})")
        return LanguageError(f"logical form {self._short()}: {what} at end of text")

    def peek(self) -> str | None:
        return self.tokens[self.i][1] if self.i < len(self.tokens) else None

    def kind(self) -> str | None:
        return self.tokens[self.i][0] if self.i < len(self.tokens) else None

    def take(self, expected: str | None = None) -> str:
        if self.i >= len(self.tokens):
            raise self.error(f"expected {expected!r}" if expected else "unexpected end")
        tok = self.tokens[self.i][1]
        if expected is not None and tok != expected:
            raise self.error(f"expected {expected!r}")
        self.i += 1
        return tok

    # term := binder | conjunction
    def term(self, bound: frozenset[str]) -> Term:
        self.depth += 1
        if self.depth > _MAX_DEPTH:
            raise self.error("logical form nested too deeply")
        try:
            tok = self.peek()
            if tok in ("lambda", "\\", "λ", "exists", "∃"):
                self.take()
                if self.kind() != "id" or self.peek() in _KEYWORDS:
                    raise self.error("expected a variable name after a binder")
                var = self.take()
                self.take(".")
                body = self.term(bound | {var})
                return Lambda(var, body) if tok in ("lambda", "\\", "λ") else Exists(var, body)
            parts = [self.atom(bound)]
            while self.peek() in ("&", "∧"):
                self.take()
                if self.peek() in ("lambda", "\\", "λ", "exists", "∃"):
                    parts.append(self.term(bound))
                else:
                    parts.append(self.atom(bound))
            return And(tuple(parts)) if len(parts) > 1 else parts[0]
        finally:
            self.depth -= 1

    def atom(self, bound: frozenset[str]) -> Term:
        tok = self.peek()
        kind = self.kind()
        if tok == "(":
            self.take()
            inner = self.term(bound)
            self.take(")")
            return self.applications(inner, bound)
        if kind == "id" and tok not in _KEYWORDS:
            name = self.take()
            if self.peek() == "(":
                args = self.arglist(bound)
                if name in bound:
                    out: Term = Var(name)
                    for a in args:
                        out = App(out, a)
                    return self.applications(out, bound)
                if not args:
                    raise self.error(f"predicate {name!r} needs at least one argument")
                return Pred(name, tuple(args))
            return Var(name) if name in bound else Const(name)
        if kind == "num":
            return Const(self.take())
        if kind == "str":
            raw = self.take()[1:-1]
            return Const(re.sub(r"\\(.)", r"\1", raw))
        raise self.error("expected a term")

    def arglist(self, bound: frozenset[str]) -> list[Term]:
        self.take("(")
        args: list[Term] = []
        if self.peek() == ")":
            self.take()
            return args
        while True:
            args.append(self.term(bound))
            if self.peek() == ",":
                self.take()
                continue
            self.take(")")
            return args

    def applications(self, fn: Term, bound: frozenset[str]) -> Term:
        while self.peek() == "(":
            for a in self.arglist(bound):
                fn = App(fn, a)
        return fn


def parse_lf(text: str) -> Term:
    """Read the documented ASCII syntax. Raises :class:`LanguageError` on bad text."""
    if not isinstance(text, str):
        raise LanguageError(f"a logical form must be text, not {type(text).__name__}")
    if len(text) > _MAX_LF_CHARS:
        raise LanguageError(f"logical form is too long ({len(text)} characters)")
    reader = _Reader(text)
    if not reader.tokens:
        raise LanguageError("logical form is empty")
    term = reader.term(frozenset())
    if reader.i != len(reader.tokens):
        raise reader.error("unexpected text after the logical form")
    return term
