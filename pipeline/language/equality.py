"""Equality of logical forms: syntactic, alpha (bound-variable renaming) and canonical.

``==`` on terms is syntactic. :func:`alpha_equal` is equality after beta reduction and
up to renaming of bound variables. :func:`canonical` additionally flattens conjunctions,
moves existentials to the front of their lambda body (prenex form), drops duplicate
conjuncts and vacuous quantifiers and orders conjuncts deterministically, so
``drink(x) & food(y)`` and ``food(y) & drink(x)`` have the same canonical form.
:func:`lf_equal` (canonical equality) is the equality used for exact-match accuracy:
it holds exactly when two LFs of the conjunctive-existential fragment denote the same
query for every knowledge base (up to the rare symmetric graph patterns the ordering
heuristic cannot tell apart).
"""

from __future__ import annotations

from collections.abc import Callable

from pipeline.language.lf_text import format_lf
from pipeline.language.operators import OR
from pipeline.language.reduction import beta_reduce
from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var, children, conj
from pipeline.language.variables import free_vars, fresh_name, substitute

__all__ = ["alpha_equal", "alpha_normal", "canonical", "lf_equal"]


_NAMES = ("x", "y", "z", "w", "v", "u")


def _canon_name(i: int) -> str:
    return _NAMES[i] if i < len(_NAMES) else f"x{i}"


def _rename_binders(term: Term, new_name: Callable[[str], str]) -> Term:
    """``term`` with each binder's variable (and its bound occurrences) renamed to
    ``new_name(var)``, called once per binder in pre-order."""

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
        new = new_name(t.var)
        body = go(t.body, {**env, t.var: new})
        return Lambda(new, body) if isinstance(t, Lambda) else Exists(new, body)

    return go(term, {})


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

    return _rename_binders(term, lambda _var: next_name())


def alpha_normal(term: Term) -> Term:
    """``term`` with bound variables renamed x, y, z, ... in binder order (no reduction)."""
    return _rename_bound(term)


def alpha_equal(a: Term, b: Term) -> bool:
    """Equal after beta reduction, up to renaming of bound variables (conjunct order counts)."""
    return _rename_bound(beta_reduce(a)) == _rename_bound(beta_reduce(b))


def _prenex(term: Term, avoid: set[str]) -> Term:
    """Flatten, pull existentials out of conjunctions, drop vacuous ones and duplicates.

    The arguments of a predicate (the scopes of ``not``, ``or`` and the sets of ``rank_*``)
    are normalised inside: nothing is lifted out of them."""
    if isinstance(term, Var | Const):
        return term
    if isinstance(term, Pred):
        if all(isinstance(a, Var | Const) for a in term.args):
            return term
        return Pred(term.name, tuple(_prenex(a, avoid) for a in term.args))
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
                new = fresh_name(var, avoid | outer_free | set(binders))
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
        parts = [_skeleton(a, order) for a in t.args]
        if t.name == OR:
            parts.sort()
        return t.name + "(" + ",".join(parts) + ")"
    if isinstance(t, And):
        return "&(" + ",".join(sorted(_skeleton(c, order) for c in t.conjuncts)) + ")"
    if isinstance(t, App):
        return "@(" + _skeleton(t.fn, order) + "," + _skeleton(t.arg, order) + ")"
    tag = "L" if isinstance(t, Lambda) else "E"
    return tag + "." + _skeleton(t.body, order)


def _order_conjuncts(term: Term, order: dict[str, int]) -> Term:
    """Sort every conjunction by (variables used, shape) and the existential prefixes;
    the disjuncts of ``or`` too (it is commutative)."""
    if isinstance(term, Var | Const):
        return term
    if isinstance(term, Pred):
        if all(isinstance(a, Var | Const) for a in term.args):
            return term
        args = [_order_conjuncts(a, order) for a in term.args]
        if term.name == OR:
            args.sort(key=lambda c: (_var_key(c, order), _skeleton(c, order)))
        return Pred(term.name, tuple(args))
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

    return _rename_binders(term, lambda var: names.get(var, var))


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
