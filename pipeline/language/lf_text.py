"""The text form of logical forms (ASCII, the format of logical forms in datasets).

::

    lambda x. exists y. drink(x) & left_rel(x, y) & food(y)

- binders: ``lambda v.`` (also ``\\v.`` or ``λv.``) and ``exists v.`` (also ``∃v.``); a
  binder's body extends as far right as possible, so ``&`` binds tighter than binders;
- conjunction: ``&`` (also ``∧``); parentheses group;
- ``name(a, b)``: if ``name`` is a variable bound by an enclosing binder this is the
  application ``((name a) b)``, otherwise it is the predicate ``name`` on ``a, b``;
- an entity constant is an integer (an object id, ``3``) or a double-quoted string
  (an object name, ``"ice tea"``, ``"pretz"``);
- any other bare identifier is a variable: bound by an enclosing binder, or free
  (``y`` in ``lambda x. left_rel(x, y)``; grounding refuses free variables);
- ``(term)(arg)`` applies any term.

:func:`format_lf` prints this syntax and ``parse_lf(format_lf(t)) == t`` for every term
whose free variables are not applied to arguments.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from types import MappingProxyType

from pipeline.language.errors import LanguageError
from pipeline.language.terms import And, App, Const, Exists, Lambda, Pred, Term, Var

__all__ = ["format_lf", "parse_lf"]


_KEYWORDS = frozenset({"lambda", "exists"})
_NUMBER = re.compile(r"-?[0-9]+\Z")


def _const_text(name: str) -> str:
    """An object id as it is, any other constant quoted (a bare name is a variable)."""
    if _NUMBER.match(name):
        return name
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def format_lf(term: Term, *, names: Mapping[str, str] | None = None) -> str:
    """The documented ASCII text of ``term`` (see the module docstring).

    With ``names``, each variable and binder named in it is printed under its new name
    (the text of the renamed term, without building it)."""
    return _fmt(term, True, names or _NO_NAMES)


_NO_NAMES: Mapping[str, str] = MappingProxyType({})


def _fmt(term: Term, top: bool, names: Mapping[str, str]) -> str:
    if isinstance(term, Var):
        return names.get(term.name, term.name)
    if isinstance(term, Const):
        return _const_text(term.name)
    if isinstance(term, Pred):
        return f"{term.name}(" + ", ".join(_fmt(a, True, names) for a in term.args) + ")"
    if isinstance(term, And):
        text = " & ".join(
            _fmt(c, not isinstance(c, Lambda | Exists | And), names) for c in term.conjuncts)
        return text if top else f"({text})"
    if isinstance(term, Lambda | Exists):
        kw = "lambda" if isinstance(term, Lambda) else "exists"
        text = f"{kw} {names.get(term.var, term.var)}. {_fmt(term.body, True, names)}"
        return text if top else f"({text})"
    # App: collect curried arguments, print them one parenthesised group each
    args: list[Term] = []
    fn: Term = term
    while isinstance(fn, App):
        args.append(fn.arg)
        fn = fn.fn
    args.reverse()
    head = names.get(fn.name, fn.name) if isinstance(fn, Var) else f"({_fmt(fn, True, names)})"
    return head + "".join(f"({_fmt(a, True, names)})" for a in args)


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
            return Var(name)  # bound, or a free variable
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
