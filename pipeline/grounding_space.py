"""Space for grounding: nearness, betweenness and orders, on geometry or on the relation graph.

The logical constants ``near_rel``, ``next_rel``, ``between`` and ``rank_*``
(:mod:`pipeline.language.operators`) need more than the six relation sets. A
:class:`Space` gives each of them two answers, a *certain* one and a *possible* one:

- on a KB **with geometry** (every object has a ``position`` and a ``size``) both are
  computed from the boxes, with the thresholds of :class:`SpatialConfig` (metres), and
  agree except at ties;
- on a KB **without geometry** (the hand-written Table 1) the relation graph decides
  where it can: ``between`` holds when y and z lie on opposite sides of x along one axis
  (``left_rel(y, x) & left_rel(x, z)``: certain); x is certainly *not* near y when an
  object lies between them along an axis, and possibly near otherwise (nothing is
  certainly near: the graph has no distances); orders come from the relations' transitive
  closure (``left_rel`` for "leftmost", ``above_rel`` for "highest"; for "nearest to z",
  a is nearer than b when a lies between b and z along an axis).

Ranks: over a set S and a strict order P (geometry: key(a) < key(b) - ``tie_m``; graph:
the closure above), x can be the k-th of S exactly when ``|{s: P(s, x)}| <= k - 1 <=
|S| - 1 - |{s: P(x, s)}|`` (the positions x takes in the orders that extend P); the
k-th is certain when only one object can be it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from pipeline.errors import PipelineError
from pipeline.kb import KBObject, KnowledgeBase, Relation

__all__ = ["Pairs", "Space", "SpatialConfig", "Triples"]

Pairs = frozenset[tuple[int, int]]
Triples = frozenset[tuple[int, int, int]]

# the graph order behind each rank order: a precedes b when REL(a, b)
_ORDER_RELATION: Mapping[str, Relation] = {
    "left": Relation.LEFT, "right": Relation.RIGHT, "front": Relation.FRONT,
    "behind": Relation.BEHIND, "above": Relation.ABOVE, "below": Relation.BELOW}
_AXES = (Relation.LEFT, Relation.FRONT, Relation.ABOVE)  # one direction per axis


@dataclass(frozen=True, slots=True)
class SpatialConfig:
    """Thresholds of the spatial constants, in metres (used on KBs with geometry).

    - ``near_m`` (0.20): x is near y when the gap between their boxes is at most this;
    - ``next_to_m`` (0.10): x is next to (beside) y when the gap between their boxes is at
      most this and their vertical extents overlap (side by side, not stacked);
    - ``between_m`` (0.10): x is between y and z when x's centre projects (on the table
      plane) strictly inside the segment between their centres, at most this far from it;
    - ``tie_m`` (0.01): two objects closer than this along an order (or in distance) are
      tied: either can be the leftmost, nearest, ... (undecided).
    """

    near_m: float = 0.20
    next_to_m: float = 0.10
    between_m: float = 0.10
    tie_m: float = 0.01

    def __post_init__(self) -> None:
        for name in ("near_m", "next_to_m", "between_m", "tie_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise PipelineError(f"SpatialConfig.{name} must be a finite number of "
                                    f"metres >= 0, not {value!r}")


def _gap(a: KBObject, b: KBObject, axes: Iterable[int]) -> float:
    """Euclidean distance between two axis-aligned boxes along ``axes`` (0 if touching)."""
    assert a.position and a.size and b.position and b.size
    total = 0.0
    for i in axes:
        d = abs(a.position[i] - b.position[i]) - (a.size[i] + b.size[i]) / 2
        if d > 0:
            total += d * d
    return math.sqrt(total)


@dataclass(slots=True)
class Space:
    """Nearness, betweenness and orders of one KB (build once per KB; caches results)."""

    kb: KnowledgeBase
    config: SpatialConfig = field(default_factory=SpatialConfig)
    _objects: dict[int, KBObject] = field(default_factory=dict)
    _closure: dict[Relation, dict[int, frozenset[int]]] = field(default_factory=dict)
    _cache: dict[object, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._objects = {o.id: o for o in self.kb.objects}

    @property
    def has_geometry(self) -> bool:
        """Every object has a position and a size."""
        return bool(self.kb.objects) and all(
            o.position is not None and o.size is not None for o in self.kb.objects)

    # ------------------------------------------------------------------ graph
    def closure(self, rel: Relation) -> dict[int, frozenset[int]]:
        """``a -> {b : REL(a, b)}`` through chains of the relation (transitive closure)."""
        got = self._closure.get(rel)
        if got is not None:
            return got
        direct: dict[int, set[int]] = {}
        for a, b in self.kb.pairs(rel):
            direct.setdefault(a, set()).add(b)
        out: dict[int, frozenset[int]] = {}
        for a in direct:
            seen: set[int] = set()
            todo = list(direct[a])
            while todo:
                b = todo.pop()
                if b in seen or b == a:
                    continue
                seen.add(b)
                todo.extend(direct.get(b, ()))
            out[a] = frozenset(seen)
        self._closure[rel] = out
        return out

    def _between_graph(self, x: int, a: int, b: int) -> bool:
        for rel in _AXES:
            c = self.closure(rel)
            if (x in c.get(a, ()) and b in c.get(x, ())) or (
                    x in c.get(b, ()) and a in c.get(x, ())):
                return True
        return False

    # ------------------------------------------------------------------ nearness
    def near(self, kind: str) -> tuple[Pairs, Pairs]:
        """(certain, possible) pairs of ``near_rel`` (``kind="near"``) or ``next_rel``
        (``kind="next"``)."""
        key = ("near", kind)
        got = self._cache.get(key)
        if got is not None:
            return got  # type: ignore[return-value]
        ids = self.kb.ids
        certain: set[tuple[int, int]] = set()
        possible: set[tuple[int, int]] = set()
        if self.has_geometry:
            cfg = self.config
            for a in ids:
                for b in ids:
                    if a >= b:
                        continue
                    oa, ob = self._objects[a], self._objects[b]
                    if kind == "next":
                        ok = _gap(oa, ob, (0, 1)) <= cfg.next_to_m and _gap(oa, ob, (2,)) == 0
                    else:
                        ok = _gap(oa, ob, (0, 1, 2)) <= cfg.near_m
                    if ok:
                        certain.update(((a, b), (b, a)))
            possible = set(certain)
        else:
            for a in ids:
                for b in ids:
                    if a < b and not any(self._between_graph(c, a, b) for c in ids
                                         if c not in (a, b)):
                        possible.update(((a, b), (b, a)))
        out = (frozenset(certain), frozenset(possible))
        self._cache[key] = out
        return out

    def between(self) -> tuple[Triples, Triples]:
        """(certain, possible) triples ``(x, y, z)``: x between y and z."""
        got = self._cache.get("between")
        if got is not None:
            return got  # type: ignore[return-value]
        ids = self.kb.ids
        found: set[tuple[int, int, int]] = set()
        for x in ids:
            for y in ids:
                for z in ids:
                    if y < z and x not in (y, z) and self._is_between(x, y, z):
                        found.update(((x, y, z), (x, z, y)))
        out = (frozenset(found), frozenset(found))
        self._cache["between"] = out
        return out

    def _is_between(self, x: int, y: int, z: int) -> bool:
        if not self.has_geometry:
            return self._between_graph(x, y, z)
        px, py, pz = (self._objects[i].position for i in (x, y, z))
        assert px and py and pz
        dx, dy = pz[0] - py[0], pz[1] - py[1]
        length2 = dx * dx + dy * dy
        if length2 == 0:
            return False
        t = ((px[0] - py[0]) * dx + (px[1] - py[1]) * dy) / length2
        if not 0 < t < 1:
            return False
        cx, cy = py[0] + t * dx, py[1] + t * dy
        return math.hypot(px[0] - cx, px[1] - cy) <= self.config.between_m

    # ------------------------------------------------------------------ orders
    def precedes(self, order: str, ref: int | None = None) -> dict[int, frozenset[int]]:
        """``a -> {b : a comes before b}`` in ``order`` (``near``/``far``: from ``ref``)."""
        key = ("order", order, ref)
        got = self._cache.get(key)
        if got is not None:
            return got  # type: ignore[return-value]
        out: dict[int, frozenset[int]]
        if self.has_geometry:
            keys = {i: self._key(order, i, ref) for i in self.kb.ids}
            tie = self.config.tie_m
            out = {a: frozenset(b for b in keys if keys[a] < keys[b] - tie) for a in keys}
        elif order in _ORDER_RELATION:
            out = self.closure(_ORDER_RELATION[order])
        else:
            assert ref is not None
            nearer: dict[int, set[int]] = {}
            for a in self.kb.ids:
                for b in self.kb.ids:
                    if ref not in (a, b) and a != b and self._between_graph(a, b, ref):
                        nearer.setdefault(a, set()).add(b)
            if order == "far":
                far: dict[int, set[int]] = {}
                for a, bs in nearer.items():
                    for b in bs:
                        far.setdefault(b, set()).add(a)
                nearer = far
            out = {a: frozenset(bs) for a, bs in nearer.items()}
        self._cache[key] = out
        return out

    def _key(self, order: str, i: int, ref: int | None) -> float:
        o = self._objects[i]
        assert o.position and o.size
        x, y, z = o.position
        top, bottom = z + o.size[2] / 2, z - o.size[2] / 2
        if order in ("near", "far"):
            assert ref is not None
            d = _gap(o, self._objects[ref], (0, 1, 2))
            return d if order == "near" else -d
        return {"left": -y, "right": y, "front": x, "behind": -x, "above": -top,
                "below": bottom}[order]

    def rank(self, order: str, members: frozenset[int], k: int,
             ref: int | None = None) -> tuple[frozenset[int], frozenset[int]]:
        """(certain, possible) k-th objects of ``members`` in ``order`` (1 = first)."""
        pool = members - {ref} if ref is not None else members
        before = self.precedes(order, ref)
        n = len(pool)
        possible = set()
        for x in pool:
            ahead = sum(1 for s in pool if x in before.get(s, ()))
            behind = len(before.get(x, frozenset()) & pool)
            if ahead <= k - 1 <= n - 1 - behind:
                possible.add(x)
        certain = frozenset(possible) if len(possible) == 1 else frozenset()
        return certain, frozenset(possible)
