"""The logical constants beyond conjunction: negation, disjunction, ranks, space.

They are written as predicates of the text form (the ASCII syntax is unchanged), with
arguments that may be truth values or sets, not only entities:

==============================  ==============  ==========================================
constant                        arguments       meaning
==============================  ==============  ==========================================
``not(A)``                      ``t``           negation: ``drink(x) & not(bottle(x))``
``or(A, B, ...)``               ``t, t, ...``   disjunction: ``or(drink(x), snack(x))``
``rank_left(x, S, k)``          ``e, <e,t>, e`` x is the k-th of the set S from the left
``rank_near(x, S, k, z)``       ``e, <e,t>,     x is the k-th of S nearest to z
                                e, e``
``between(x, y, z)``            ``e, e, e``     x is between y and z
``near_rel(x, y)``              ``e, e``        x is near y
``next_rel(x, y)``              ``e, e``        x is next to (beside) y
==============================  ==============  ==========================================

The orders of ``rank_*`` are :data:`RANK_ORDERS`: ``left right front behind above below``
(``rank_left(x, S, 1)``: the leftmost of S; ``rank_above``: the highest) and ``near
far`` with a reference object (``rank_far(x, S, 1, z)``: the one of S farthest from z).
``k`` is a number constant (``1``, ``2``). Grounding (:mod:`pipeline.grounding`) gives
them their meaning on a knowledge base; this module only names them and their types.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

__all__ = [
    "BETWEEN",
    "NEAR",
    "NEXT",
    "NOT",
    "OR",
    "RANK_ORDERS",
    "SIGNATURES",
    "rank_order",
    "rank_predicate",
]

NOT = "not"
OR = "or"
BETWEEN = "between"
NEAR = "near_rel"
NEXT = "next_rel"

#: The orders of the rank constants; ``near`` and ``far`` take a reference object.
RANK_ORDERS = ("left", "right", "front", "behind", "above", "below", "near", "far")
_WITH_REFERENCE = frozenset({"near", "far"})

# argument kinds: "e" entity, "t" truth value, "s" set (<e,t>), "*t" any number of t
_SIGS: dict[str, tuple[str, ...]] = {NOT: ("t",), OR: ("*t",), BETWEEN: ("e", "e", "e"),
                                     NEAR: ("e", "e"), NEXT: ("e", "e")}
for _order in RANK_ORDERS:
    _SIGS[f"rank_{_order}"] = ("e", "s", "e", "e") if _order in _WITH_REFERENCE else (
        "e", "s", "e")

#: The argument kinds of each logical constant: ``e`` entity, ``t`` truth value, ``s`` a
#: set (``<e,t>``), ``*t`` one or more truth values. Other predicates take entities.
SIGNATURES: Mapping[str, tuple[str, ...]] = MappingProxyType(_SIGS)


def rank_predicate(order: str) -> str:
    """``"left"`` -> ``"rank_left"``."""
    if order not in RANK_ORDERS:
        raise ValueError(f"unknown rank order {order!r} (expected one of {RANK_ORDERS})")
    return f"rank_{order}"


def rank_order(predicate: str) -> str | None:
    """``"rank_left"`` -> ``"left"``; ``None`` for a predicate that is not a rank."""
    if predicate.startswith("rank_") and predicate[5:] in RANK_ORDERS:
        return predicate[5:]
    return None
