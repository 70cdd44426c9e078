"""Who blocks whom: the blocking graph of a knowledge base, relevance and a horizon bound.

Object ``y`` *blocks* ``x`` when ``y`` is in front of ``x`` (``behind(x, y)``) or ``y``
stands on ``x`` (``above(y, x)``): the paper's second and third preconditions of
``grasp(x)``. Such a relation only ends when ``y`` is grasped, so every object that
blocks the target, directly or through a chain of blockers, must be grasped before it.

This gives the planner two things, both computed here in plain Python:

- **relevance**: only the target and its transitive blockers (:meth:`BlockingGraph.
  relevant`) ever need to move; moving anything else cannot enable a grasp that matters;
- **a lower bound** on the plan length (:meth:`BlockingGraph.lower_bound`): every blocker
  is grasped and, since the hand holds one object and only the target can be handed
  over, put down again before the next grasp: ``2 * blockers + 1`` steps to hold the
  target, one more to give it;
- by the same argument, **the earliest step** at which each object can be grasped
  (:meth:`BlockingGraph.earliest_grasps`): ``2 *`` its own transitive blockers;
- **interchangeable objects** (:meth:`BlockingGraph.interchangeable_ranks`): objects with
  the same blockers that block the same objects, which a plan may take in any order.

A cycle among the relevant objects (A in front of B, B on A, ...) means no order of
grasps exists; :meth:`BlockingGraph.find_cycle` finds one before any solving starts.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning.plan import Goal

__all__ = ["BlockingGraph"]


@dataclass(frozen=True, slots=True)
class BlockingGraph:
    """``blockers[x]`` holds the objects that block ``x`` directly."""

    blockers: Mapping[int, frozenset[int]]

    @classmethod
    def from_pairs(cls, ids: Iterable[int], behind: Iterable[tuple[int, int]],
                   above: Iterable[tuple[int, int]]) -> BlockingGraph:
        """From ``behind(x, y)`` pairs (``y`` blocks ``x``) and ``above(x, y)`` pairs
        (``x`` blocks ``y``)."""
        out: dict[int, set[int]] = {i: set() for i in ids}
        for x, y in behind:
            out.setdefault(x, set()).add(y)
        for x, y in above:
            out.setdefault(y, set()).add(x)
        return cls(MappingProxyType({k: frozenset(v) for k, v in sorted(out.items())}))

    @classmethod
    def from_kb(cls, kb: KnowledgeBase) -> BlockingGraph:
        return cls.from_pairs(kb.ids, kb.pairs(Relation.BEHIND), kb.pairs(Relation.ABOVE))

    def direct(self, x: int) -> frozenset[int]:
        """The objects that block ``x`` directly."""
        return self.blockers.get(x, frozenset())

    def relevant(self, target: int) -> frozenset[int]:
        """The target and every object that blocks it, directly or transitively."""
        seen = {target}
        todo = [target]
        while todo:
            for y in self.direct(todo.pop()):
                if y not in seen:
                    seen.add(y)
                    todo.append(y)
        return frozenset(seen)

    def lower_bound(self, target: int, goal: Goal = Goal.HOLD) -> int:
        """A true lower bound on the number of steps of any plan (see the module doc)."""
        blockers = len(self.relevant(target)) - 1
        return 2 * blockers + 1 + (1 if goal is Goal.GIVE else 0)

    def earliest_grasps(self, objects: Iterable[int]) -> dict[int, int]:
        """For each of ``objects``, the first step (0-based) at which any plan can grasp it.

        Every transitive blocker of ``x`` must be grasped and put down before ``x`` is
        grasped (:meth:`lower_bound`'s argument applied to ``x``), two steps each, so no
        plan grasps ``x`` before step ``2 * blockers(x)``. A necessary condition, not a
        schedule: it says nothing about the order of the blockers.
        """
        return {x: 2 * (len(self.relevant(x)) - 1) for x in objects}

    def interchangeable_ranks(self, objects: Iterable[int], target: int) -> dict[int, int]:
        """For each of ``objects``: how many lower ids are interchangeable with it.

        Two objects other than the target are interchangeable when they have the same
        direct blockers and block the same objects among ``objects`` (the movable ones:
        the others are never grasped; the kind of relation does not matter:
        ``behind(z, x)`` and ``above(x, y)`` both end exactly when ``x`` is grasped). Such
        objects never block each other in an acyclic scene, and swapping their names in a
        plan gives a valid plan of the same length, so some shortest plan grasps each
        class in increasing id order: the member of rank ``k`` after ``k`` others of its
        class, each grasped and put down first. Search control (``search.lp``'s
        symmetry breaking) may therefore delay its first grasp by ``2 * k`` steps.
        """
        objs = sorted(set(objects))
        blocks: dict[int, set[int]] = {x: set() for x in objs}
        for x in objs:  # objects outside ``objects`` never move: what they do not matter
            for y in self.direct(x):
                if y in blocks:
                    blocks[y].add(x)
        classes: dict[tuple[frozenset[int], frozenset[int]], int] = {}
        ranks: dict[int, int] = {}
        for x in objs:
            if x == target:
                ranks[x] = 0
                continue
            key = (self.direct(x), frozenset(blocks[x]))
            ranks[x] = classes.get(key, 0)
            classes[key] = ranks[x] + 1
        return ranks

    def find_cycle(self, target: int) -> tuple[int, ...] | None:
        """A cycle among the target's transitive blockers, or ``None``.

        The cycle ``(c0, ..., ck)`` has ``c(i+1)`` blocking ``c(i)`` and ``c0`` blocking
        ``ck``: c0 waits for c1, which waits for c2, ..., and ck waits for c0.
        The search is depth-first in increasing id order, so the answer is deterministic.
        """
        colour: dict[int, int] = {}  # 1: on the current path, 2: finished
        path: list[int] = []
        stack: list[tuple[int, list[int]]] = [(target, sorted(self.direct(target)))]
        colour[target] = 1
        path.append(target)
        while stack:
            node, pending = stack[-1]
            if not pending:
                stack.pop()
                path.pop()
                colour[node] = 2
                continue
            nxt = pending.pop(0)
            state = colour.get(nxt, 0)
            if state == 1:
                return tuple(path[path.index(nxt):])
            if state == 0:
                colour[nxt] = 1
                path.append(nxt)
                stack.append((nxt, sorted(self.direct(nxt))))
        return None

    @staticmethod
    def explain(kb: KnowledgeBase, blocked: int, blocker: int) -> str:
        """Why ``blocker`` blocks ``blocked``, in words from the KB relations."""
        why = []
        if (blocked, blocker) in kb.pairs(Relation.BEHIND):
            why.append(f"{blocker} is in front of {blocked}")
        if (blocker, blocked) in kb.pairs(Relation.ABOVE):
            why.append(f"{blocker} is on {blocked}")
        return " and ".join(why) or f"{blocker} blocks {blocked}"
