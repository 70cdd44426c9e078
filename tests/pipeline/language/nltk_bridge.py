"""The seed lexicon as an ``nltk.ccg`` lexicon, to compare the two parsers (tests, benchmark).

nltk's CCG has no unary type-changing rules, so the lexicon's two rules are compiled into
entries: every ``N`` entry also gets category ``NP`` (bare nouns), and every ``PP`` or
``PP/NP`` entry also gets ``N\\N`` or ``(N\\N)/NP`` with the rule's semantics composed in.
Multi-word phrases become single tokens joined by ``_``; :func:`nltk_tokens` segments a
sentence greedily, longest phrase first. Coordination (``and``) and ``PP/PP`` fillers
are left out, and so are the entries beyond the paper's fragment (negation, ranks,
gapped relatives, between): sentences that need them are not compared.
"""

from __future__ import annotations

from collections.abc import Iterator

from pipeline.language import (
    And,
    App,
    Const,
    Exists,
    Lambda,
    LexEntry,
    Lexicon,
    Pred,
    Term,
    Var,
    beta_reduce,
    canonical,
    parse_lf,
    predicates,
    tokenize,
)
from pipeline.language.ccg import Category, Functor, Primitive, format_category
from pipeline.language.operators import SIGNATURES

_BASIC = frozenset({"S", "NP", "N", "PP"})

__all__ = ["NltkParser", "nltk_lexicon_text", "nltk_tokens", "to_nltk_semantics"]


def _applied_vars(t: Term, out: set[str]) -> None:
    if isinstance(t, App):
        f: Term = t
        while isinstance(f, App):
            _applied_vars(f.arg, out)
            f = f.fn
        if isinstance(f, Var):
            out.add(f.name)
        else:
            _applied_vars(f, out)
    elif isinstance(t, Pred):
        for a in t.args:
            _applied_vars(a, out)
    elif isinstance(t, And):
        for c in t.conjuncts:
            _applied_vars(c, out)
    elif isinstance(t, Lambda | Exists):
        _applied_vars(t.body, out)


def to_nltk_semantics(term: Term) -> str:
    """nltk.sem.logic text; variables used as functions become upper case (``F``)."""
    fn_vars: set[str] = set()
    _applied_vars(term, fn_vars)

    def name(v: str) -> str:
        return v.upper() if v in fn_vars else v

    def go(t: Term) -> str:
        if isinstance(t, Var):
            return name(t.name)
        if isinstance(t, Const):
            return t.name
        if isinstance(t, Pred):
            return f"{t.name}(" + ",".join(go(a) for a in t.args) + ")"
        if isinstance(t, And):
            return "(" + " & ".join(go(c) for c in t.conjuncts) + ")"
        if isinstance(t, Lambda):
            return f"\\{name(t.var)}.{go(t.body)}"
        if isinstance(t, Exists):
            return f"exists {name(t.var)}.{go(t.body)}"
        fn = go(t.fn)
        if not isinstance(t.fn, Var | App):
            fn = f"({fn})"
        return f"{fn}({go(t.arg)})"

    return go(term)


def _compiled(lexicon: Lexicon) -> Iterator[LexEntry]:
    rules = {r.name: r for r in lexicon.rules}
    n, np_, pp = Primitive("N"), Primitive("NP"), Primitive("PP")
    postmod = rules.get("pp_postmod")
    for e in lexicon.unique_entries():
        if e.words == ("and",) or (isinstance(e.category, Functor) and e.category.arg == pp
                                   and e.category.result == pp):
            continue
        if any(p.name in SIGNATURES for p in predicates(e.semantics)) or any(
                p.name not in _BASIC for p in _primitives(e.category)):
            continue  # beyond the paper's fragment (negation, ranks, gaps): not compared
        yield e
        if e.category == n and "bare_noun" in rules:
            yield LexEntry(e.words, np_, e.semantics, e.source)
        if postmod is None:
            continue
        mod = Functor(n, "\\", n)
        if e.category == pp:
            yield LexEntry(e.words, mod, beta_reduce(App(postmod.semantics, e.semantics)))
        elif isinstance(e.category, Functor) and e.category.result == pp and \
                e.category.slash == "/":
            sem = Lambda("q", beta_reduce(App(postmod.semantics, App(e.semantics, Var("q")))))
            yield LexEntry(e.words, Functor(mod, "/", e.category.arg), beta_reduce(sem))


def _primitives(cat: Category) -> list[Primitive]:
    if isinstance(cat, Primitive):
        return [cat]
    return [*_primitives(cat.result), *_primitives(cat.arg)]


def _nltk_category(cat: Category) -> str:
    if isinstance(cat, Primitive):
        return format_category(cat)
    return f"({_nltk_category(cat.result)}{cat.slash}{_nltk_category(cat.arg)})"


def nltk_lexicon_text(lexicon: Lexicon, start: str = "S") -> str:
    """The compiled lexicon; ``start`` (the root nltk reports parses of) comes first."""
    prims = ["S", "NP", "N", "PP"]
    prims.remove(start)
    lines = [":- " + ", ".join([start, *prims])]
    for e in _compiled(lexicon):
        cat = _nltk_category(e.category)
        lines.append(f"{'_'.join(e.words)} => {cat} {{{to_nltk_semantics(e.semantics)}}}")
    return "\n".join(lines)


def nltk_tokens(text: str, lexicon: Lexicon) -> list[str]:
    words = tokenize(text)
    out: list[str] = []
    i = 0
    maxlen = lexicon.max_phrase_length
    while i < len(words):
        for j in range(min(len(words), i + maxlen), i, -1):
            if tuple(words[i:j]) in lexicon:
                out.append("_".join(words[i:j]))
                i = j
                break
        else:
            out.append(words[i])
            i += 1
    return out


class NltkParser:
    """``nltk.ccg`` (its chart, rules and semantics) with application rules."""

    def __init__(self, lexicon: Lexicon) -> None:
        from nltk.ccg import chart
        from nltk.ccg import lexicon as nltk_lexicon

        self.lexicon = lexicon
        self._chart = chart
        self._lex = nltk_lexicon.fromstring(nltk_lexicon_text(lexicon), include_semantics=True)
        self._rules = chart.ApplicationRuleSet

    def lf_set(self, text: str) -> set[Term]:
        """The canonical LFs of every parse with a primitive root category (N, NP, S[...])."""
        from nltk.ccg.api import PrimitiveCategory
        from nltk.tree import Tree

        chart = self._chart
        tokens = nltk_tokens(text, self.lexicon)
        ch = chart.CCGChart(list(tokens))
        n = ch.num_leaves()
        for index in range(n):
            for token in self._lex.categories(ch.leaf(index)):
                ch.insert(chart.CCGLeafEdge(index, token, ch.leaf(index)), ())
        # CKY, as nltk's CCGChartParser.parse, which reports the start category only
        for span in range(2, n + 1):
            for start in range(0, n - span + 1):
                for part in range(1, span):
                    mid, end = start + part, start + span
                    for left in list(ch.select(span=(start, mid))):
                        for right in list(ch.select(span=(mid, end))):
                            for rule in self._rules:
                                for _ in rule.apply(ch, self._lex, left, right):
                                    pass
        out: set[Term] = set()
        for edge in list(ch.select(start=0, end=n)):
            if not isinstance(edge.lhs(), PrimitiveCategory) or edge.lhs().categ() == "PP":
                continue
            for tree in ch.trees(edge, complete=True, tree_class=Tree):
                token, _ = tree.label()
                out.add(canonical(parse_lf(str(token.semantics()))))
        return out
