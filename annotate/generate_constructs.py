"""Generated examples of the constructs beyond the paper (issue 13 B).

Negation ("the drink that is not behind a box", "any box except the pretz"), disjunction
("a drink or a snack"), superlatives and ordinals by position ("the leftmost drink",
"the second bottle from the right"), "nearest to" / "farthest from", "between",
object-gap relative clauses ("the box that the water is in front of"), counting and
yes/no questions. As for the paper's fragment (:mod:`annotate.generate`), every example's
grounding is computed twice: by grounding its logical form, and by an independent
computation written here over the KB's rows and boxes; an example on which the two
disagree is refused (:class:`~annotate.generate.GeneratorError`). Only sets the KB decides
are emitted (a superlative whose two best objects are closer than
``SpatialConfig.tie_m`` along the order is left out).

Examples are drawn from their own random stream (seeded by the scene), after the paper
fragment's, so that adding them changes none of those.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Sequence

from annotate.phrasings import (
    CONSTRUCT_FAMILIES,
    FRAMES,
    GAP_RELATION_PHRASES,
    RELATION_PHRASES,
    SUPERLATIVES,
    ConstructFamily,
    article,
    plural_form,
)
from pipeline.grounding_space import SpatialConfig
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import UserAct, predicate_name

__all__ = ["Construct", "construct_examples"]

Construct = tuple[str, str, frozenset[int], UserAct, ConstructFamily, tuple[str, ...]]
"""(sentence, LF text, grounding, act, family, tags)."""

_TIE = SpatialConfig().tie_m
_BETWEEN = SpatialConfig().between_m


def _cat(kb: KnowledgeBase, c: str) -> frozenset[int]:
    return kb.with_category(c)


def _geometric(kb: KnowledgeBase) -> bool:
    return bool(kb.objects) and all(o.position is not None and o.size is not None
                                    for o in kb.objects)


def _key(o: KBObject, order: str) -> float:
    assert o.position and o.size
    x, y, z = o.position
    return {"left": -y, "right": y, "front": x, "behind": -x,
            "above": -(z + o.size[2] / 2)}[order]


def _gap(a: KBObject, b: KBObject) -> float:
    assert a.position and a.size and b.position and b.size
    return math.sqrt(sum(max(0.0, abs(a.position[i] - b.position[i])
                             - (a.size[i] + b.size[i]) / 2) ** 2 for i in range(3)))


def _kth(values: Sequence[tuple[float, int]], k: int) -> int | None:
    """The k-th smallest id when the order is strict by more than the tie margin."""
    ranked = sorted(values)
    if len(ranked) < k:
        return None
    keys = [v for v, _ in ranked]
    if any(keys[i + 1] - keys[i] <= _TIE for i in range(len(keys) - 1)):
        return None
    return ranked[k - 1][1]


def _is_between(x: KBObject, a: KBObject, b: KBObject) -> bool:
    assert x.position and a.position and b.position
    (px, py, _), (ax, ay, _), (bx, by, _) = x.position, a.position, b.position
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    if length2 == 0:
        return False
    t = ((px - ax) * dx + (py - ay) * dy) / length2
    return 0 < t < 1 and math.hypot(px - (ax + t * dx), py - (ay + t * dy)) <= _BETWEEN


def _np(word: str, rng: random.Random) -> str:
    return f"{rng.choice(['the', article(word)])} {word}"


def construct_examples(kb: KnowledgeBase, rng: random.Random, families: Sequence[str],
                       per_family: int = 2) -> list[Construct]:
    """Up to ``per_family`` examples of each construct family in ``families`` for ``kb``."""
    objs = {o.id: o for o in kb.objects}
    names = [o.name for o in kb.objects
             if sum(1 for p in kb.objects if p.name == o.name) == 1]
    cats = sorted(kb.categories)
    if not cats or not names:
        return []
    geo = _geometric(kb)
    out: list[Construct] = []
    makers: dict[ConstructFamily, Callable[[], Construct | None]] = {}
    tags: list[str] = []

    def rel_phrase(rel: Relation, table: object = RELATION_PHRASES) -> str:
        tag, text = rng.choice(list(table[rel]))  # type: ignore[index]
        tags.append(f"rel={tag}")
        return text

    def framed(np: str) -> str:
        tag, frame = rng.choice(FRAMES)
        tags.append(f"frame={tag}")
        return frame.format(np=np)

    def name_of(n: str) -> tuple[str, frozenset[int]]:
        pid = predicate_name(n)
        return pid, frozenset(o.id for o in kb.objects if predicate_name(o.name) == pid)

    def negation() -> Construct | None:
        head, other = rng.choice(cats), rng.choice(cats)
        if rng.random() < 0.5:
            if head == other:
                return None
            got = _cat(kb, head) - _cat(kb, other)
            lf = f"lambda x. {predicate_name(head)}(x) & not({predicate_name(other)}(x))"
            np = f"the {head} {rng.choice(['that', 'which'])} is not {article(other)} {other}"
        else:
            rel = rng.choice(list(Relation))
            land = _cat(kb, other)
            got = frozenset(x for x in _cat(kb, head)
                            if not kb.related(x, rel) & land)
            lf = (f"lambda x. {predicate_name(head)}(x) & not(exists y. {rel.predicate}(x, y)"
                  f" & {predicate_name(other)}(y))")
            np = (f"the {head} {rng.choice(['that', 'which'])} is not {rel_phrase(rel)} "
                  f"{_np(other, rng)}")
        return framed(np), lf, got, UserAct.REQUEST, ConstructFamily.NEGATION, ()

    def exception() -> Construct | None:
        head, name = rng.choice(cats), rng.choice(names)
        pid, named = name_of(name)
        got = _cat(kb, head) - named
        word = rng.choice(["except", "but", "other than"])
        lf = f"lambda x. {predicate_name(head)}(x) & not({pid}(x))"
        return (framed(f"any {head} {word} the {name}"), lf, got, UserAct.REQUEST,
                ConstructFamily.NEGATION, ())

    def disjunction() -> Construct | None:
        a, b = rng.sample(cats, 2) if len(cats) > 1 else (cats[0], cats[0])
        if a == b:
            return None
        got = _cat(kb, a) | _cat(kb, b)
        lf = f"lambda x. or({predicate_name(a)}(x), {predicate_name(b)}(x))"
        return (framed(f"{article(a)} {a} or {article(b)} {b}"), lf, got, UserAct.REQUEST,
                ConstructFamily.DISJUNCTION, ())

    def superlative() -> Construct | None:
        if not geo:
            return None
        word, order = rng.choice(SUPERLATIVES)
        tags.append(f"superlative={word}")
        head = rng.choice(cats)
        best = _kth([(_key(objs[i], order), i) for i in _cat(kb, head)], 1)
        if best is None:
            return None
        lf = f"lambda x. rank_{order}(x, lambda y. {predicate_name(head)}(y), 1)"
        return (framed(f"the {word} {head}"), lf, frozenset({best}), UserAct.REQUEST,
                ConstructFamily.SUPERLATIVE, ())

    def ordinal() -> Construct | None:
        if not geo:
            return None
        k = rng.choice([1, 2, 3])
        side = rng.choice(["left", "right"])
        head = rng.choice(cats)
        got = _kth([(_key(objs[i], side), i) for i in _cat(kb, head)], k)
        if got is None:
            return None
        nth = ("first", "second", "third")[k - 1]
        lf = f"lambda x. rank_{side}(x, lambda y. {predicate_name(head)}(y), {k})"
        return (framed(f"the {nth} {head} from the {side}"), lf, frozenset({got}),
                UserAct.REQUEST, ConstructFamily.SUPERLATIVE, ())

    def nearest() -> Construct | None:
        if not geo:
            return None
        head, name = rng.choice(cats), rng.choice(names)
        pid, named = name_of(name)
        (ref,) = named
        far = rng.random() < 0.3
        pool = [((-1 if far else 1) * _gap(objs[i], objs[ref]), i)
                for i in _cat(kb, head) if i != ref]
        got = _kth(pool, 1)
        if got is None:
            return None
        word = rng.choice(["farthest from", "furthest from"] if far
                          else ["nearest to", "closest to"])
        lf = (f"lambda x. exists z. {pid}(z) & rank_{'far' if far else 'near'}"
              f"(x, lambda y. {predicate_name(head)}(y), 1, z)")
        return (framed(f"the {head} {word} the {name}"), lf, frozenset({got}),
                UserAct.REQUEST, ConstructFamily.SUPERLATIVE, ())

    def between() -> Construct | None:
        if not geo or len(names) < 2:
            return None
        head = rng.choice(cats)
        a, b = rng.sample(names, 2)
        (ia,), (ib,) = name_of(a)[1], name_of(b)[1]
        got = frozenset(x for x in _cat(kb, head) if x not in (ia, ib)
                        and _is_between(objs[x], objs[ia], objs[ib]))
        if not got:
            return None
        lf = (f"lambda x. exists y. exists z. {predicate_name(head)}(x) & between(x, y, z) & "
              f"{name_of(a)[0]}(y) & {name_of(b)[0]}(z)")
        return (framed(f"the {head} between the {a} and the {b}"), lf, got, UserAct.REQUEST,
                ConstructFamily.BETWEEN, ())

    def gap() -> Construct | None:
        head, name = rng.choice(cats), rng.choice(names)
        pid, named = name_of(name)
        rel = rng.choice(list(Relation))
        got = frozenset(x for x in _cat(kb, head) if kb.related(x, rel.inverse) & named)
        if not got:
            return None
        lf = f"lambda x. exists y. {predicate_name(head)}(x) & {rel.predicate}(y, x) & {pid}(y)"
        text = (f"the {head} {rng.choice(['that', 'which'])} the {name} is "
                f"{rel_phrase(rel, GAP_RELATION_PHRASES)}")
        return framed(text), lf, got, UserAct.REQUEST, ConstructFamily.GAP, ()

    def question(count: bool) -> Construct | None:
        head, name = rng.choice(cats), rng.choice(names)
        pid, named = name_of(name)
        rel = rng.choice(list(Relation))
        got = frozenset(x for x in _cat(kb, head) if kb.related(x, rel) & named)
        lf = f"lambda x. exists y. {predicate_name(head)}(x) & {rel.predicate}(x, y) & {pid}(y)"
        if count:
            text = f"how many {plural_form(head)} are {rel_phrase(rel)} the {name}?"
            return text, lf, got, UserAct.COUNT, ConstructFamily.COUNT, ()
        text = f"is there {article(head)} {head} {rel_phrase(rel)} the {name}?"
        return text, lf, got, UserAct.YESNO, ConstructFamily.YESNO, ()

    makers = {ConstructFamily.NEGATION: lambda: negation() if rng.random() < 0.7 else exception(),
              ConstructFamily.DISJUNCTION: disjunction,
              ConstructFamily.SUPERLATIVE: lambda: rng.choice([superlative, ordinal, nearest])(),
              ConstructFamily.BETWEEN: between, ConstructFamily.GAP: gap,
              ConstructFamily.COUNT: lambda: question(True),
              ConstructFamily.YESNO: lambda: question(False)}
    for family in CONSTRUCT_FAMILIES:
        if family not in families:
            continue
        made = 0
        for _attempt in range(6 * per_family):
            if made >= per_family:
                break
            tags.clear()
            got = makers[family]()
            if got is None:
                continue
            out.append((*got[:5], tuple(tags)))
            made += 1
    return out
