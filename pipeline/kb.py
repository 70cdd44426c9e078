"""The perception knowledge base (KB): objects and the six spatial relation sets.

This is the paper's Table 1 as a typed value. Perception produces it, language grounds
queries in it, planning reads the blocking relations from it.

Relations are directed pairs ``(x, y)`` meaning "x REL y" from the robot's point of view,
for instance ``(1, 2) in kb.relations[Relation.LEFT]`` reads "1 is to the left of 2".
Every relation has an inverse (left/right, front/behind, above/below) and a KB always
holds both directions: :meth:`KnowledgeBase.create` closes the sets under inversion and
rejects contradictions.

The JSON form (``format: kejia.kb/1``) is documented in ``docs/knowledge-base.md``.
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
    "KBObject",
    "KnowledgeBase",
    "Relation",
]

KB_FORMAT = "kejia.kb/1"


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


@dataclass(frozen=True, slots=True)
class KnowledgeBase:
    """Objects (ordered by id) and the six relation sets, closed under inversion.

    Build one with :meth:`create` (which validates and completes the relations) or
    :meth:`from_json`; the plain constructor trusts its arguments.
    """

    objects: tuple[KBObject, ...]
    relations: Mapping[Relation, frozenset[tuple[int, int]]] = field(
        default_factory=lambda: _freeze_relations({}))

    # ------------------------------------------------------------------ building
    @classmethod
    def create(cls, objects: Iterable[KBObject],
               relations: Mapping[Relation, Iterable[tuple[int, int]]] | None = None,
               ) -> KnowledgeBase:
        """Validate ``objects`` and ``relations`` and close the relations under inversion.

        Raises :class:`KBError` on duplicate ids, relations naming unknown objects or an
        object with itself, and contradictions (x left of y and x right of y).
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
            for x, y in pairs:
                x, y = int(x), int(y)
                for end in (x, y):
                    if end not in known:
                        raise KBError(f"relation {rel.value}({x}, {y}) names unknown object {end}")
                if x == y:
                    raise KBError(f"relation {rel.value}({x}, {y}) relates an object to itself")
                closed[rel].add((x, y))
                closed[rel.inverse].add((y, x))
        for a, b in _CONTRADICTORY:
            clash = closed[a] & closed[b]
            if clash:
                x, y = min(clash)
                raise KBError(
                    f"contradictory relations: {x} is both {a.value} and {b.value} of {y}")
        return cls(objs, _freeze_relations(closed))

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

    def related(self, object_id: int, relation: Relation) -> frozenset[int]:
        """The ``y`` with ``relation(object_id, y)``: the row of Table 1."""
        return frozenset(y for x, y in self.relations[relation] if x == object_id)

    @property
    def categories(self) -> frozenset[str]:
        return frozenset(c for o in self.objects for c in o.categories)

    # ------------------------------------------------------------------ JSON form
    def to_json_dict(self) -> dict[str, Any]:
        """The documented JSON form: one entry per object with its relation rows."""
        out_objects = []
        for o in self.objects:
            entry: dict[str, Any] = {"id": o.id, "name": o.name, "categories": list(o.categories)}
            if o.position is not None:
                entry["position"] = [float(v) for v in o.position]
            if o.size is not None:
                entry["size"] = [float(v) for v in o.size]
            entry["confidence"] = float(o.confidence)
            rows = {r.value: sorted(self.related(o.id, r)) for r in Relation}
            entry["relations"] = {k: v for k, v in rows.items() if v}
            out_objects.append(entry)
        return {"format": KB_FORMAT, "frame": "base_link", "objects": out_objects}

    def dumps(self) -> str:
        """The JSON form as text: indented, with lists of scalars kept on one line."""
        text = json.dumps(self.to_json_dict(), indent=2, ensure_ascii=False)
        # Newlines inside a list of scalars are structural (strings escape theirs).
        return _INLINE_LIST.sub(
            lambda m: "[" + re.sub(r",\n\s*", ", ", m.group(1).strip()) + "]", text) + "\n"

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any]) -> KnowledgeBase:
        if not isinstance(data, Mapping):
            raise KBError("a knowledge base must be a JSON object with an 'objects' list")
        fmt = data.get("format", KB_FORMAT)
        if fmt != KB_FORMAT:
            raise KBError(f"unsupported knowledge base format {fmt!r} (expected {KB_FORMAT!r})")
        raw_objects = data.get("objects")
        if not isinstance(raw_objects, list):
            raise KBError("a knowledge base needs an 'objects' list")
        objects: list[KBObject] = []
        relations: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
        for i, entry in enumerate(raw_objects):
            where = f"objects[{i}]"
            try:
                oid = int(entry["id"])
                name = str(entry["name"])
                cats = entry.get("categories", [])
                if not isinstance(cats, list) or not all(isinstance(c, str) for c in cats):
                    raise KBError(f"{where}.categories must be a list of strings")
                pos = _vec3(entry.get("position"), f"{where}.position")
                size = _vec3(entry.get("size"), f"{where}.size")
                conf = float(entry.get("confidence", 1.0))
                rows = entry.get("relations", {})
                if not isinstance(rows, Mapping):
                    raise KBError(f"{where}.relations must map relation names to id lists")
                for rel_name, targets in rows.items():
                    try:
                        rel = Relation(rel_name)
                    except ValueError as err:
                        raise KBError(
                            f"{where}.relations: unknown relation {rel_name!r} "
                            f"(expected one of {[r.value for r in Relation]})") from err
                    relations[rel].extend((oid, int(t)) for t in targets)
            except KBError:
                raise
            except (KeyError, TypeError, ValueError) as err:
                raise KBError(f"{where} is malformed: {err!r}") from err
            objects.append(KBObject(oid, name, tuple(cats), pos, size, conf))
        return cls.create(objects, relations)

    @classmethod
    def loads(cls, text: str) -> KnowledgeBase:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise KBError(f"knowledge base is not valid JSON: {err}") from err
        return cls.from_json_dict(data)


_INLINE_LIST = re.compile(r'\[((?:[^\[\]{}"]|"(?:[^"\\]|\\.)*")*)\]')


def _vec3(value: Any, where: str) -> Vec3 | None:
    if value is None:
        return None
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise KBError(f"{where} must be a list of three numbers")
    x, y, z = (float(v) for v in value)
    return (x, y, z)
