"""The perception knowledge base (KB): objects and the six spatial relation sets.

This is the paper's Table 1 as a typed value. Perception produces it, language grounds
queries in it, planning reads the blocking relations from it.

Relations are directed pairs ``(x, y)`` meaning "x REL y" from the robot's point of view,
for instance ``(1, 2) in kb.relations[Relation.LEFT]`` reads "1 is to the left of 2".
Every relation has an inverse (left/right, front/behind, above/below) and a KB always
holds both directions: :meth:`KnowledgeBase.create` closes the sets under inversion and
rejects contradictions.

The JSON form (``format: kejia.kb/1``) is documented in ``docs/knowledge-base.md`` and
read strictly by :mod:`pipeline.kb_format`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from types import MappingProxyType
from typing import Any

from pipeline.errors import KBError

__all__ = [
    "KB_FORMAT",
    "KB_FRAME",
    "KBObject",
    "KnowledgeBase",
    "Probabilities",
    "Relation",
]

KB_FORMAT = "kejia.kb/1"
KB_FRAME = "base_link"


class Relation(StrEnum):
    """The six spatial relations of the paper, named as in the JSON form."""

    FRONT = "front"
    BEHIND = "behind"
    LEFT = "left"
    RIGHT = "right"
    ABOVE = "above"
    BELOW = "below"

    @property
    def inverse(self) -> Relation:
        return _INVERSE[self]

    @property
    def predicate(self) -> str:
        """The logical-form predicate name, e.g. ``left_rel``."""
        return f"{self.value}_rel"

    @classmethod
    def from_predicate(cls, name: str) -> Relation:
        if not name.endswith("_rel"):
            raise KBError(f"{name!r} is not a relation predicate (expected e.g. 'left_rel')")
        try:
            return cls(name[: -len("_rel")])
        except ValueError as err:
            raise KBError(f"unknown relation predicate {name!r}") from err


_INVERSE = {
    Relation.FRONT: Relation.BEHIND,
    Relation.BEHIND: Relation.FRONT,
    Relation.LEFT: Relation.RIGHT,
    Relation.RIGHT: Relation.LEFT,
    Relation.ABOVE: Relation.BELOW,
    Relation.BELOW: Relation.ABOVE,
}

# Pairs of relations that cannot both hold between the same ordered pair of objects.
_CONTRADICTORY = ((Relation.LEFT, Relation.RIGHT), (Relation.FRONT, Relation.BEHIND),
                  (Relation.ABOVE, Relation.BELOW))

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class KBObject:
    """One recognised object.

    ``position`` is the centre of the object's box and ``size`` its extents along x, y, z,
    in metres in ``base_link`` (x forward, y left, z up). Both are ``None`` when the KB was
    written by hand (the paper's Table 1 has no geometry). ``categories`` holds every class
    the object belongs to (e.g. ``("drink", "bottle")``); the object's name is not one.
    """

    id: int
    name: str
    categories: tuple[str, ...]
    position: Vec3 | None = None
    size: Vec3 | None = None
    confidence: float = 1.0

    def has_category(self, category: str) -> bool:
        return category in self.categories


def _freeze_relations(rel: Mapping[Relation, Iterable[tuple[int, int]]]) -> Mapping[
        Relation, frozenset[tuple[int, int]]]:
    return MappingProxyType({r: frozenset(rel.get(r, ())) for r in Relation})


Probabilities = Mapping[Relation, Mapping[tuple[int, int], float]]


def _freeze_probabilities(
        probs: Mapping[Relation, Mapping[tuple[int, int], float]]) -> Probabilities:
    return MappingProxyType({r: MappingProxyType(dict(sorted(probs.get(r, {}).items())))
                             for r in Relation})


@dataclass(frozen=True, slots=True)
class KnowledgeBase:
    """Objects (ordered by id) and the six relation sets, closed under inversion.

    ``probabilities`` optionally holds, for related pairs only, how likely the relation is
    (perception's per-pair probability, in [0, 1]; the inverse pair has the same value);
    see :meth:`probability`. Build one with :meth:`create` (which validates and completes
    the relations) or :meth:`loads` / :meth:`from_json_dict` (which also check the JSON
    form strictly, :mod:`pipeline.kb_format`); the plain constructor trusts its arguments.
    """

    objects: tuple[KBObject, ...]
    relations: Mapping[Relation, frozenset[tuple[int, int]]] = field(
        default_factory=lambda: _freeze_relations({}))
    probabilities: Probabilities = field(default_factory=lambda: _freeze_probabilities({}))

    # ------------------------------------------------------------------ building
    @classmethod
    def create(cls, objects: Iterable[KBObject],
               relations: Mapping[Relation, Iterable[tuple[int, int]]] | None = None,
               probabilities: Mapping[Relation, Mapping[tuple[int, int], float]] | None = None,
               ) -> KnowledgeBase:
        """Validate ``objects``, ``relations`` and ``probabilities`` and close the relations
        (and probabilities) under inversion.

        Raises :class:`KBError` on duplicate ids, relations naming unknown objects or an
        object with itself, contradictions (x left of y and x right of y), a probability
        outside [0, 1], for a pair that is not related, or different for a pair and its
        inverse.
        """
        objs = tuple(sorted(objects, key=lambda o: o.id))
        ids = [o.id for o in objs]
        if len(set(ids)) != len(ids):
            dup = sorted({i for i in ids if ids.count(i) > 1})
            raise KBError(f"duplicate object ids in knowledge base: {dup}")
        known = set(ids)
        closed: dict[Relation, set[tuple[int, int]]] = {r: set() for r in Relation}
        for rel, pairs in (relations or {}).items():
            rel = Relation(rel)
            given = [(int(x), int(y)) for x, y in pairs]
            ends = {x for x, _ in given} | {y for _, y in given}
            if not ends <= known or any(x == y for x, y in given):
                for x, y in given:  # the first bad pair, in the order given
                    for end in (x, y):
                        if end not in known:
                            raise KBError(
                                f"relation {rel.value}({x}, {y}) names unknown object {end}")
                    if x == y:
                        raise KBError(
                            f"relation {rel.value}({x}, {y}) relates an object to itself")
            closed[rel].update(given)
            closed[rel.inverse].update((y, x) for x, y in given)
        for a, b in _CONTRADICTORY:
            clash = closed[a] & closed[b]
            if clash:
                x, y = min(clash)
                raise KBError(
                    f"contradictory relations: {x} is both {a.value} and {b.value} of {y}")
        probs: dict[Relation, dict[tuple[int, int], float]] = {r: {} for r in Relation}
        for rel, values in (probabilities or {}).items():
            rel = Relation(rel)
            for (x, y), p in values.items():
                p = float(p)
                if not 0.0 <= p <= 1.0:
                    raise KBError(f"probability of {rel.value}({x}, {y}) is {p!r}, "
                                  "not in [0, 1]")
                if (x, y) not in closed[rel]:
                    raise KBError(f"probability given for {rel.value}({x}, {y}), which is "
                                  "not a relation of the knowledge base")
                for key, pair in ((rel, (x, y)), (rel.inverse, (y, x))):
                    old = probs[key].setdefault(pair, p)
                    if old != p:
                        raise KBError(
                            f"{key.value}({pair[0]}, {pair[1]}) has two probabilities, "
                            f"{old!r} and {p!r} (a pair and its inverse share one)")
        return cls(objs, _freeze_relations(closed), _freeze_probabilities(probs))

    # ------------------------------------------------------------------ queries
    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(o.id for o in self.objects)

    def object(self, object_id: int) -> KBObject:
        for o in self.objects:
            if o.id == object_id:
                return o
        raise KBError(f"no object with id {object_id} in the knowledge base")

    def with_category(self, category: str) -> frozenset[int]:
        """Ids of the objects of ``category``; ``object`` and ``thing`` match every object."""
        if category in ("object", "thing"):
            return frozenset(self.ids)
        return frozenset(o.id for o in self.objects if category in o.categories)

    def pairs(self, relation: Relation) -> frozenset[tuple[int, int]]:
        return self.relations[relation]

    def probability(self, relation: Relation, x: int, y: int) -> float:
        """How likely ``relation(x, y)`` is: the stored probability; 1.0 for a related pair
        without one (hand-written KBs); 0.0 for a pair that is not related."""
        if (x, y) not in self.relations[relation]:
            return 0.0
        return self.probabilities[relation].get((x, y), 1.0)

    def related(self, object_id: int, relation: Relation) -> frozenset[int]:
        """The ``y`` with ``relation(object_id, y)``: the row of Table 1."""
        return frozenset(y for x, y in self.relations[relation] if x == object_id)

    @property
    def categories(self) -> frozenset[str]:
        return frozenset(c for o in self.objects for c in o.categories)

    # ------------------------------------------------------------------ JSON form
    def to_json_dict(self) -> dict[str, Any]:
        """The documented JSON form: one entry per object with its relation rows (and its
        rows of probabilities, when the KB has any)."""
        # One pass over the pairs (not one per object): rows[id][relation] = sorted ids.
        rows: dict[int, dict[str, list[int]]] = {o.id: {} for o in self.objects}
        probs: dict[int, dict[str, dict[str, float]]] = {o.id: {} for o in self.objects}
        for r in Relation:
            for x, y in sorted(self.relations[r]):
                rows[x].setdefault(r.value, []).append(y)
            for (x, y), p in sorted(self.probabilities[r].items()):
                probs[x].setdefault(r.value, {})[str(y)] = p
        out_objects = []
        for o in self.objects:
            entry: dict[str, Any] = {"id": o.id, "name": o.name, "categories": list(o.categories)}
            if o.position is not None:
                entry["position"] = [float(v) for v in o.position]
            if o.size is not None:
                entry["size"] = [float(v) for v in o.size]
            entry["confidence"] = float(o.confidence)
            entry["relations"] = rows[o.id]
            if probs[o.id]:
                entry["relation_probabilities"] = probs[o.id]
            out_objects.append(entry)
        return {"format": KB_FORMAT, "frame": KB_FRAME, "objects": out_objects}

    def dumps(self) -> str:
        """The JSON form as text: indented, with lists of scalars kept on one line."""
        text = json.dumps(self.to_json_dict(), indent=2, ensure_ascii=False)
        # Newlines inside a list of scalars are structural (strings escape theirs).
        return _INLINE_LIST.sub(
            lambda m: "[" + re.sub(r",\n\s*", ", ", m.group(1).strip()) + "]", text) + "\n"

    @classmethod
    def from_json_dict(cls, data: Any) -> KnowledgeBase:
        """The KB of a parsed ``kejia.kb/1`` document, checked strictly
        (:func:`pipeline.kb_format.kb_from_json_dict`)."""
        from pipeline.kb_format import kb_from_json_dict

        return kb_from_json_dict(data)

    @classmethod
    def loads(cls, text: str | bytes) -> KnowledgeBase:
        """The KB of a ``kejia.kb/1`` text (:func:`pipeline.kb_format.kb_loads`)."""
        from pipeline.kb_format import kb_loads

        return kb_loads(text)


_INLINE_LIST = re.compile(r'\[((?:[^\[\]{}"]|"(?:[^"\\]|\\.)*")*)\]')
