"""Types of logical forms: ``e`` (entities), ``t`` (truth values), functions ``<a,b>``.

:func:`type_of` infers them by unification (predicates take entities and give truth
values; existentials range over entities).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

from pipeline.language.errors import LanguageError
from pipeline.language.lf_text import format_lf
from pipeline.language.operators import SIGNATURES
from pipeline.language.terms import And, Const, Exists, Lambda, Pred, Term, Var

__all__ = ["FnType", "Type", "binder_types", "type_of"]


@dataclass(frozen=True, slots=True)
class FnType:
    arg: Type
    result: Type

    def __str__(self) -> str:
        return f"<{self.arg},{self.result}>"


class _TVar:
    """A type variable while inferring; ``ref`` is what unification bound it to (equal
    only to itself: each is made once)."""

    __slots__ = ("id", "ref")

    def __init__(self, id: int) -> None:
        self.id = id
        self.ref: Type | None = None

    def __str__(self) -> str:
        return f"?{self.id}"


Type: TypeAlias = str | FnType | _TVar  # "e", "t", functions; _TVar only while inferring


_ARG_TYPES: dict[str, Type] = {"e": "e", "t": "t", "*t": "t"}  # else a set: <e,t>
_SET_TYPE = FnType("e", "t")


def type_of(term: Term) -> Type:
    """The type of ``term``: ``"e"``, ``"t"`` or a :class:`FnType` (see :func:`_infer`)."""
    return _infer(term)[0]


def binder_types(term: Term) -> dict[str, Type]:
    """The inferred type of each binder's variable, by name (for terms whose binders have
    distinct names, e.g. after :func:`alpha_normal`). Raises like :func:`type_of`."""
    return _infer(term)[1]


def _infer(term: Term) -> tuple[Type, dict[str, Type]]:
    """The type of ``term``: ``"e"``, ``"t"`` or a :class:`FnType`.

    Predicate arguments are entities (the logical constants of
    :mod:`~pipeline.language.operators` also take truth values and sets) and predicates
    are truth-valued; conjuncts and
    quantifier bodies are truth values; existentials range over entities. Variables whose
    type nothing constrains default to ``e``. Raises :class:`LanguageError` when the term
    is ill-typed (``drink(x) & x``, ``drink(lambda y. food(y))``).
    """
    counter = [0]

    def new() -> _TVar:
        counter[0] += 1
        return _TVar(counter[0])

    def walk(t: Type) -> Type:
        while isinstance(t, _TVar) and t.ref is not None:
            t = t.ref
        return t

    def occurs(v: _TVar, t: Type) -> bool:
        t = walk(t)
        if t == v:
            return True
        return isinstance(t, FnType) and (occurs(v, t.arg) or occurs(v, t.result))

    def unify(a: Type, b: Type, where: Term) -> None:
        if a is b:
            return
        a, b = walk(a), walk(b)
        if a == b:
            return
        if isinstance(a, _TVar):
            if occurs(a, b):
                raise LanguageError(f"ill-typed logical form (infinite type) at {format_lf(where)}")
            a.ref = b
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
            sig = SIGNATURES.get(t.name)
            if sig is None:  # a KB predicate: entity arguments
                for a in t.args:
                    if isinstance(a, Const) or (isinstance(a, Var) and env.get(a.name) == "e"):
                        continue  # an entity already
                    unify(infer(a, env), "e", a)
                return "t"
            if sig != ("*t",) and len(sig) != len(t.args):
                raise LanguageError(f"ill-typed logical form: {t.name} takes {len(sig)} "
                                    f"arguments, {format_lf(t)} has {len(t.args)}")
            for i, a in enumerate(t.args):
                kind = sig[0 if sig == ("*t",) else i]
                unify(infer(a, env), _ARG_TYPES.get(kind) or _SET_TYPE, a)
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
