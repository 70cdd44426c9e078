"""The action theory in plain Python: states, preconditions and effects.

This is the same theory as ``theory.lp``, written independently of ASP so that a plan
can be checked (:mod:`.validate`) and optimal plans searched (:mod:`.bfs`) without
trusting the solver. A state holds the fluents of the paper: which ``behind(x, y)`` and
``above(x, y)`` relations still hold, what the hand holds, and which objects were handed
over to the user.

- ``grasp(x)``: needs an empty hand, nothing on ``x`` (no ``above(y, x)``), nothing in
  front of ``x`` (no ``behind(x, y)``), and ``x`` still on the table; afterwards the
  robot holds ``x``, ``x`` no longer stands on anything (``above(x, y)`` ends) and no
  longer hides anything (``behind(z, x)`` ends).
- ``putdown(x)``: needs ``x`` in the hand; sets it down in free space, clear of every
  other object (no relation starts), hand empty.
- ``give(x)``: needs ``x`` in the hand and ``x`` the target; the user takes it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning.plan import Action, Goal

__all__ = ["State"]


@dataclass(frozen=True, slots=True)
class State:
    """The fluents at one time step (hashable: the search keys on it)."""

    objects: frozenset[int]
    behind: frozenset[tuple[int, int]]
    above: frozenset[tuple[int, int]]
    holding: int | None = None
    given: frozenset[int] = frozenset()

    @classmethod
    def initial(cls, kb: KnowledgeBase) -> State:
        return cls(frozenset(kb.ids), kb.pairs(Relation.BEHIND), kb.pairs(Relation.ABOVE))

    def on_table(self, x: int) -> bool:
        return x in self.objects and x not in self.given and self.holding != x

    def violation(self, action: Action, x: int, target: int) -> tuple[str, str] | None:
        """The first precondition of ``action(x)`` that fails here, as ``(name, why)``."""
        if x not in self.objects:
            return "exists", f"there is no object {x} in the scene"
        if action is Action.GRASP:
            if self.holding is not None:
                return "hand-empty", f"the hand already holds {self.holding}"
            if x in self.given:
                return "on-table", f"{x} was handed over to the user"
            on_top = sorted(y for y, z in self.above if z == x)
            if on_top:
                return "nothing-on-top", f"{_ids(on_top)} {_be(on_top)} on {x}"
            in_front = sorted(y for z, y in self.behind if z == x)
            if in_front:
                return "nothing-in-front", f"{_ids(in_front)} {_be(in_front)} in front of {x}"
            return None
        if self.holding != x:
            held = "nothing" if self.holding is None else str(self.holding)
            return "holding", f"the hand holds {held}, not {x}"
        if action is Action.GIVE and x != target:
            return "is-target", f"only the target {target} is handed over, not {x}"
        return None

    def apply(self, action: Action, x: int) -> State:
        """The successor state; call only when :meth:`violation` is ``None``."""
        if action is Action.GRASP:
            return replace(
                self, holding=x,
                above=frozenset(p for p in self.above if p[0] != x),
                behind=frozenset(p for p in self.behind if p[1] != x))
        if action is Action.PUTDOWN:
            return replace(self, holding=None)
        return replace(self, holding=None, given=self.given | {x})

    def reached(self, goal: Goal, target: int) -> bool:
        if goal is Goal.HOLD:
            return self.holding == target
        return target in self.given


def _ids(ids: list[int]) -> str:
    return ", ".join(map(str, ids))


def _be(ids: list[int]) -> str:
    return "is" if len(ids) == 1 else "are"
