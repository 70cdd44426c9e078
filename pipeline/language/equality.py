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

from collections.abc import Callable, Iterator
from typing import Any

from pipeline.language.lf_text import format_lf
from pipeline.language.operators import OR
from pipeline.language.reduction import beta_reduce
from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var, conj
from pipeline.language.variables import free_vars, fresh_name, substitute

__all__ = ["alpha_equal", "alpha_normal", "canonical", "lf_equal"]


_NAMES = ("x", "y", "z", "w", "v", "u")
_UNSET: Any = object()  # a memo not set yet
_set = object.__setattr__  # memos on frozen terms


def _canon_name(i: int) -> str:
    return _NAMES[i] if i < len(_NAMES) else f"x{i}"


def _rename_binders(term: Term, new_name: Callable[[str], str]) -> Term:
    """``term`` with each binder's variable (and its bound occurrences) renamed to
    ``new_name(var)``, called once per binder in pre-order. The new names must avoid the
    free variables of ``term`` (the result has the same ones). Subterms that renaming
    leaves as they are stay the same objects; memos are carried over."""
    normal: bool | None = getattr(term, "_bn", None)
    out = _Renamer(new_name, bool(normal)).go(term, {})
    if out is not term:
        object.__setattr__(out, "_fv", free_vars(term))
        if normal is not None:
            object.__setattr__(out, "_bn", normal)
    return out


def _bound_names(free: frozenset[str]) -> Iterator[str]:
    """x, y, z, w, v, u, x6, x7, ... without the names in ``free``."""
    i = 0
    while True:
        name = _canon_name(i)
        i += 1
        if name not in free:
            yield name


def _placeholder_names(free: frozenset[str]) -> Iterator[str]:
    """_b1, _b2, ... without the names in ``free``."""
    i = 0
    while True:
        i += 1
        name = f"_b{i}"
        if name not in free:
            yield name


def _is_renamed(term: Term, names: Iterator[str]) -> bool:
    """Whether the binders of ``term`` in pre-order are named ``names`` (then renaming
    them so gives ``term`` back)."""
    stack = [term]
    while stack:
        t = stack.pop()
        if isinstance(t, Pred):
            stack.extend(reversed(t.args))
        elif isinstance(t, And):
            stack.extend(reversed(t.conjuncts))
        elif isinstance(t, App):
            stack.append(t.arg)
            stack.append(t.fn)
        elif isinstance(t, Exists | Lambda):
            if t.var != next(names):
                return False
            stack.append(t.body)
    return True


def _rename_bound(term: Term) -> Term:
    """Bound variables renamed x, y, z, ... in pre-order of their binders.

    Memoised on ``term`` (the ``_an`` memo: ``None`` when ``term`` is its own renaming,
    else the renamed term, which is marked as its own). Subterms that renaming leaves as
    they are stay the same objects (with their memos); the result has the free variables
    of ``term`` and is beta-normal when ``term`` is (both recorded on it)."""
    done: Term | None = getattr(term, "_an", _UNSET)
    if done is not _UNSET:
        return term if done is None else done
    names = _bound_names(free_vars(term))
    out = _rename_binders(term, lambda _var: next(names))
    _set(out, "_an", None)
    if out is not term:
        _set(term, "_an", out)
    return out


class _Renamer:
    """The walk of :func:`_rename_binders`: each binder takes the name ``new_name(var)``;
    rebuilt nodes of a beta-normal term are marked normal (renaming keeps normality)."""

    __slots__ = ("new_name", "normal")

    def __init__(self, new_name: Callable[[str], str], normal: bool) -> None:
        self.new_name = new_name
        self.normal = normal

    def go(self, t: Term, env: dict[str, str]) -> Term:
        out: Term
        if isinstance(t, Pred | And):
            old = t.args if isinstance(t, Pred) else t.conjuncts
            parts: list[Term] = []
            changed = False
            for a in old:
                if isinstance(a, Var):  # inline: the most common argument
                    new = env.get(a.name)
                    if new is not None and new != a.name:
                        b: Term = Var(new)
                        if self.normal:
                            _set(b, "_bn", True)
                        changed = True
                    else:
                        b = a
                elif isinstance(a, Const):
                    b = a
                else:
                    b = self.go(a, env)
                    changed = changed or b is not a
                parts.append(b)
            if not changed:
                return t
            out = Pred(t.name, tuple(parts)) if isinstance(t, Pred) else And(tuple(parts))
        elif isinstance(t, Lambda | Exists):
            name = self.new_name(t.var)
            inner = env if env.get(t.var, t.var) == name else {**env, t.var: name}
            body = self.go(t.body, inner)
            if name == t.var and body is t.body:
                return t
            out = Lambda(name, body) if isinstance(t, Lambda) else Exists(name, body)
        elif isinstance(t, Var):
            new = env.get(t.name)
            if new is None or new == t.name:
                return t
            out = Var(new)
        elif isinstance(t, App):
            fn, arg = self.go(t.fn, env), self.go(t.arg, env)
            if fn is t.fn and arg is t.arg:
                return t
            out = App(fn, arg)
        else:
            return t  # a constant
        if self.normal:
            _set(out, "_bn", True)
        return out


def alpha_normal(term: Term) -> Term:
    """``term`` with bound variables renamed x, y, z, ... in binder order (no reduction)."""
    return _rename_bound(term)


def alpha_equal(a: Term, b: Term) -> bool:
    """Equal after beta reduction, up to renaming of bound variables (conjunct order counts)."""
    return _rename_bound(beta_reduce(a)) == _rename_bound(beta_reduce(b))


def _same(new: list[Term], old: tuple[Term, ...]) -> bool:
    """Whether ``new`` holds the very objects of ``old``, in order."""
    return len(new) == len(old) and all(a is b for a, b in zip(new, old, strict=True))


def _prenex(term: Term, avoid: set[str]) -> Term:
    """Flatten, pull existentials out of conjunctions, drop vacuous ones and duplicates.

    The arguments of a predicate (the scopes of ``not``, ``or`` and the sets of ``rank_*``)
    are normalised inside: nothing is lifted out of them."""
    if isinstance(term, Var | Const):
        return term
    if isinstance(term, Pred):
        if all(isinstance(a, Var | Const) for a in term.args):
            return term
        args = [_prenex(a, avoid) for a in term.args]
        return term if _same(args, term.args) else Pred(term.name, tuple(args))
    if isinstance(term, Lambda):
        body = _prenex(term.body, avoid)
        return term if body is term.body else Lambda(term.var, body)
    if isinstance(term, App):
        fn, arg = _prenex(term.fn, avoid), _prenex(term.arg, avoid)
        return term if fn is term.fn and arg is term.arg else App(fn, arg)
    if isinstance(term, Exists):
        body = _prenex(term.body, avoid)
        if term.var not in free_vars(body):
            return body
        return term if body is term.body else Exists(term.var, body)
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
    if (not binders and len(unique) > 1 and _same(unique, term.conjuncts)
            and not any(isinstance(a, And) for a in unique)):
        return term  # conj(unique) would rebuild it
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
    the disjuncts of ``or`` too (it is commutative). Unchanged subterms are kept."""
    if isinstance(term, Var | Const):
        return term
    if isinstance(term, Pred):
        if all(isinstance(a, Var | Const) for a in term.args):
            return term
        args = [_order_conjuncts(a, order) for a in term.args]
        if term.name == OR:
            args.sort(key=lambda c: (_var_key(c, order), _skeleton(c, order)))
        return term if _same(args, term.args) else Pred(term.name, tuple(args))
    if isinstance(term, App):
        fn, arg = _order_conjuncts(term.fn, order), _order_conjuncts(term.arg, order)
        return term if fn is term.fn and arg is term.arg else App(fn, arg)
    if isinstance(term, Lambda):
        body = _order_conjuncts(term.body, order)
        return term if body is term.body else Lambda(term.var, body)
    if isinstance(term, Exists):
        prefix: list[str] = []
        inner: Term = term
        while isinstance(inner, Exists):
            prefix.append(inner.var)
            inner = inner.body
        body = _order_conjuncts(inner, order)
        ordered = sorted(prefix, key=lambda v: (order.get(v, 1_000_000), v))
        if body is inner and ordered == prefix:
            return term
        for var in reversed(ordered):
            body = Exists(var, body)
        return body
    parts = [_order_conjuncts(c, order) for c in term.conjuncts]
    parts.sort(key=lambda c: (_var_key(c, order), _skeleton(c, order)))
    return term if _same(parts, term.conjuncts) else And(tuple(parts))


def _first_occurrence(term: Term) -> dict[str, int]:
    """Bound variables numbered by first occurrence (lambdas in binder order first), then
    the vacuous or unreached binders in pre-order."""
    order: dict[str, int] = {}
    head = term
    while isinstance(head, Lambda):
        order.setdefault(head.var, len(order))
        head = head.body
    used: list[str] = []  # occurrences of bound variables, in pre-order
    binders: list[str] = []  # binders, in pre-order

    def walk(t: Term, bound: frozenset[str]) -> None:
        if isinstance(t, Var):
            if t.name in bound:
                used.append(t.name)
        elif isinstance(t, Pred | And):
            for c in t.args if isinstance(t, Pred) else t.conjuncts:
                if isinstance(c, Var):
                    if c.name in bound:
                        used.append(c.name)
                elif not isinstance(c, Const):
                    walk(c, bound)
        elif isinstance(t, App):
            walk(t.fn, bound)
            walk(t.arg, bound)
        elif isinstance(t, Exists | Lambda):
            binders.append(t.var)
            walk(t.body, bound | {t.var})

    walk(term, frozenset())
    for v in used:
        order.setdefault(v, len(order))
    for v in binders:
        order.setdefault(v, len(order))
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
    free = free_vars(term)
    if _is_renamed(term, _placeholder_names(free)):
        return term
    names = _placeholder_names(free)
    return _rename_binders(term, lambda _var: next(names))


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
        if t2 is t or t2 == t:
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
