"""The ``kejia.kb/1`` JSON form, read strictly: every value checked, with its path.

:func:`kb_loads` (text) and :func:`kb_from_json_dict` (a parsed document) are what
:meth:`KnowledgeBase.loads <pipeline.kb.KnowledgeBase.loads>` and
:meth:`~pipeline.kb.KnowledgeBase.from_json_dict` call. Nothing is coerced: an id is a
JSON integer (``"23"``, ``4.9`` and ``true`` are errors, not ``[2, 3]``, ``4`` and ``1``),
a confidence or probability a number in [0, 1], a position three finite numbers; the
``format`` must be given and be ``kejia.kb/1``, the ``frame`` (optional) ``base_link``, and
an unknown field, a duplicate key or a ``NaN`` is an error. Each error is a
:class:`~pipeline.errors.KBFormatError` whose message starts with the path of the bad
value (``objects[3].relations.behind[1]: ...``).

This checker is the authority. The same rules, as far as JSON Schema can say them, are in
the shipped ``kb.schema.json`` next to this module (for other tools; nothing here reads
it), and a test checks that the two agree on valid and invalid documents. What the schema
cannot say is checked here as well and raised as a plain :class:`~pipeline.errors.KBError`
with the path: a relation or probability naming an object that is not in the KB or the
object itself, duplicate object ids, a probability for a pair that is not related, and
(by :meth:`KnowledgeBase.create <pipeline.kb.KnowledgeBase.create>`) contradictions.

Limits (documented in ``docs/knowledge-base.md``): at most :data:`MAX_KB_CHARS` characters
of text holding at most :data:`MAX_CONTAINERS` brackets, :data:`MAX_COMMAS` commas and
:data:`MAX_QUOTES` quotes (bounds on what parsing allocates), :data:`MAX_OBJECTS` objects,
:data:`MAX_RELATION_PAIRS` relation pairs (with their inverses: what the KB's own JSON form
lists), ids in ``0..MAX_ID`` (clingo's 32-bit integers),
names of at most :data:`MAX_NAME_CHARS` characters, :data:`MAX_CATEGORIES` categories of
at most :data:`MAX_CATEGORY_CHARS`, coordinates within :data:`MAX_COORDINATE_M` metres,
and JSON nested at most :data:`MAX_DEPTH` levels (the form's own depth).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from typing import Any

from pipeline.errors import KBError, KBFormatError
from pipeline.kb import KB_FORMAT, KB_FRAME, KBObject, KnowledgeBase, Relation

__all__ = [
    "MAX_CATEGORIES",
    "MAX_CATEGORY_CHARS",
    "MAX_COMMAS",
    "MAX_CONTAINERS",
    "MAX_COORDINATE_M",
    "MAX_DEPTH",
    "MAX_ID",
    "MAX_KB_CHARS",
    "MAX_NAME_CHARS",
    "MAX_OBJECTS",
    "MAX_QUOTES",
    "MAX_RELATION_PAIRS",
    "OBJECT_FIELDS",
    "ROOT_FIELDS",
    "kb_from_json_dict",
    "kb_loads",
]

MAX_KB_CHARS = 32 * 2**20
MAX_OBJECTS = 4096
MAX_RELATION_PAIRS = 200_000  # both directions counted: x left of y and y right of x are two
MAX_ID = 2**31 - 1
MAX_NAME_CHARS = 128
MAX_CATEGORIES = 16
MAX_CATEGORY_CHARS = 32
MAX_COORDINATE_M = 1000.0
# root {  objects [  entry {  relation_probabilities {  left {  (5 containers)
MAX_DEPTH = 5
# JSON objects and lists: an entry has at most 17 (itself, categories, position, size,
# relations and 6 rows, relation_probabilities and 6 maps), plus the root and its list.
MAX_CONTAINERS = 17 * MAX_OBJECTS + 2
# Commas: an entry has at most 37 of its own (between its 8 fields, 16 categories, 3 + 3
# coordinates, 6 rows, 6 maps, and after it); the ids and probabilities add one each.
MAX_COMMAS = 48 * MAX_OBJECTS + 2 * MAX_RELATION_PAIRS
# Quotes: an entry has at most 37 strings of its own (8 keys, its name, 16 categories, 6 + 6
# relation names), each probability one key; the root 5.
MAX_QUOTES = 2 * (40 * MAX_OBJECTS + MAX_RELATION_PAIRS + 8)

ROOT_FIELDS = ("format", "frame", "objects")
OBJECT_FIELDS = ("id", "name", "categories", "position", "size", "confidence", "relations",
                 "relation_probabilities")
_RELATIONS = tuple(r.value for r in Relation)


# ---------------------------------------------------------------------- text
def kb_loads(text: str | bytes) -> KnowledgeBase:
    """The KB of a ``kejia.kb/1`` text (UTF-8 bytes or a string), checked strictly."""
    if isinstance(text, bytes | bytearray):
        if len(text) > 4 * MAX_KB_CHARS:
            raise KBFormatError("", _too_long(len(text), "bytes"))
        if b"\x00" in text:
            raise KBFormatError("", "not a JSON text: it holds NUL bytes (a binary file?)")
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as err:
            raise KBFormatError(
                "", f"not a JSON text: not UTF-8 at byte {err.start} (a binary file?)") from err
    if len(text) > MAX_KB_CHARS:
        raise KBFormatError("", _too_long(len(text), "characters"))
    if "\x00" in text:
        raise KBFormatError("", "not a JSON text: it holds NUL characters (a binary file?)")
    # Bound what parsing allocates, before parsing: every JSON object or list opens with a
    # bracket, values are separated by commas, strings are quoted (upper bounds: the same
    # characters inside strings count too). A KB within the limits never exceeds these.
    for what, count, limit in (("brackets", text.count("{") + text.count("["), MAX_CONTAINERS),
                               ("commas", text.count(","), MAX_COMMAS),
                               ("quotes", text.count('"'), MAX_QUOTES)):
        if count > limit:
            raise KBFormatError("", f"{count} {what}: more than a knowledge base within the "
                                    f"limits has (at most {limit}; {MAX_OBJECTS} objects, "
                                    f"{MAX_RELATION_PAIRS} relation pairs)")
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicate_keys,
                          parse_constant=_no_constant)
    except RecursionError as err:
        raise KBFormatError("", f"JSON nested far deeper than a knowledge base (at most "
                                f"{MAX_DEPTH} levels)") from err
    except json.JSONDecodeError as err:
        raise KBFormatError("", f"not valid JSON: {err}") from err
    except ValueError as err:  # a duplicate key, NaN/Infinity, an integer of 4300+ digits
        raise KBFormatError("", f"not valid JSON: {err}") from err
    return kb_from_json_dict(data)


def _too_long(n: int, unit: str) -> str:
    return (f"{n} {unit} is larger than a knowledge base may be "
            f"({MAX_KB_CHARS} characters, {MAX_KB_CHARS // 2**20} MiB)")


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r} in a JSON object")
        out[key] = value
    return out


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


# ---------------------------------------------------------------------- document
def kb_from_json_dict(data: Any) -> KnowledgeBase:
    """The KB of a parsed ``kejia.kb/1`` document (``json.loads`` output), checked strictly."""
    _check_depth(data, "", 0)
    root = _mapping(data, "", ROOT_FIELDS, "a knowledge base (a JSON object)")
    if "format" not in root:
        raise KBFormatError("", f"missing field 'format' (expected {KB_FORMAT!r})")
    if root["format"] != KB_FORMAT:
        raise KBFormatError("format", f"unsupported knowledge base format "
                                      f"{_show(root['format'])} (expected {KB_FORMAT!r})")
    if "frame" in root and root["frame"] != KB_FRAME:
        raise KBFormatError("frame", f"the frame must be {KB_FRAME!r}, not "
                                     f"{_show(root['frame'])} (positions are in base_link)")
    if "objects" not in root:
        raise KBFormatError("", "missing field 'objects' (the list of objects)")
    entries = _list(root["objects"], "objects", MAX_OBJECTS, "a list of objects")
    objects: list[KBObject] = []
    rows: list[tuple[str, Mapping[str, list[int]]]] = []
    prob_rows: list[tuple[str, Mapping[str, Mapping[str, float]]]] = []
    for i, entry in enumerate(entries):
        where = f"objects[{i}]"
        obj, rel, probs = _object(entry, where)
        objects.append(obj)
        rows.append((where, rel))
        prob_rows.append((where, probs))
    # Beyond the schema: ids unique, relations between two different known objects.
    first: dict[int, int] = {}
    for i, o in enumerate(objects):
        if o.id in first:
            raise KBError(f"objects[{i}].id: duplicate object id {o.id} "
                          f"(also objects[{first[o.id]}].id)")
        first[o.id] = i
    relations: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    pairs = 0
    for o, (where, rel) in zip(objects, rows, strict=True):
        for name, ids in rel.items():
            pairs += len(ids)
            if pairs > MAX_RELATION_PAIRS:
                raise KBError(f"{where}.relations.{name}: more than {MAX_RELATION_PAIRS} "
                              "relation pairs in the knowledge base (the limit)")
            bad = next((j for j, y in enumerate(ids) if y not in first or y == o.id), None)
            if bad is not None:
                _known(ids[bad], o.id, first, f"{where}.relations.{name}[{bad}]")
            relations[Relation(name)].extend((o.id, y) for y in ids)
    probabilities: dict[Relation, dict[tuple[int, int], float]] = {r: {} for r in Relation}
    for o, (where, rel), (_, probs) in zip(objects, rows, prob_rows, strict=True):
        for name, values in probs.items():
            row = set(rel.get(name, ()))
            out = probabilities[Relation(name)]
            for key, p in values.items():
                y = int(key)
                if y not in row:  # the row holds known ids other than o.id only
                    at = f"{where}.relation_probabilities.{name}[\"{key}\"]"
                    _known(y, o.id, first, at)
                    raise KBError(f"{at}: a probability for {name}({o.id}, {y}), but {y} is "
                                  f"not in {where}.relations.{name}")
                out[(o.id, y)] = p
    kb = KnowledgeBase.create(objects, relations, probabilities)
    closed = sum(len(kb.pairs(r)) for r in Relation)
    if closed > MAX_RELATION_PAIRS:  # what its own JSON form would list
        raise KBError(f"objects: {closed} relation pairs with their inverses, more than the "
                      f"limit of {MAX_RELATION_PAIRS} (x left of y and y right of x count as "
                      "two)")
    return kb


def _known(y: int, x: int, first: Mapping[int, int], where: str) -> None:
    if y not in first:
        raise KBError(f"{where}: object {y} is not in the knowledge base")
    if y == x:
        raise KBError(f"{where}: object {x} is related to itself")


def _object(entry: Any, where: str) -> tuple[
        KBObject, Mapping[str, list[int]], Mapping[str, Mapping[str, float]]]:
    e = _mapping(entry, where, OBJECT_FIELDS, "an object (a JSON object)")
    for key in ("id", "name"):
        if key not in e:
            raise KBFormatError(where, f"missing field {key!r}")
    oid = _id(e["id"], f"{where}.id")
    name = _string(e["name"], f"{where}.name", MAX_NAME_CHARS)
    cats = _list(e.get("categories", []), f"{where}.categories", MAX_CATEGORIES,
                 "a list of category names")
    categories = tuple(_string(c, f"{where}.categories[{j}]", MAX_CATEGORY_CHARS)
                       for j, c in enumerate(cats))
    _unique(categories, f"{where}.categories")
    position = (_vec3(e["position"], f"{where}.position", -MAX_COORDINATE_M)
                if "position" in e else None)
    size = _vec3(e["size"], f"{where}.size", 0.0) if "size" in e else None
    confidence = _unit(e.get("confidence", 1.0), f"{where}.confidence")
    rel_map = _mapping(e.get("relations", {}), f"{where}.relations", _RELATIONS,
                       "a map from relation names to lists of ids")
    rel: dict[str, list[int]] = {}
    for rel_name, ids in rel_map.items():
        at = f"{where}.relations.{rel_name}"
        raw = _list(ids, at, MAX_OBJECTS, "a list of object ids")
        if all(type(y) is int for y in raw) and (not raw or 0 <= min(raw) <= max(raw) <= MAX_ID):
            row = raw  # the common case, checked in bulk
        else:
            row = [_id(y, f"{at}[{j}]") for j, y in enumerate(raw)]
        if len(set(row)) != len(row):
            _unique(row, at)
        rel[rel_name] = row
    prob_map = _mapping(e.get("relation_probabilities", {}),
                        f"{where}.relation_probabilities", _RELATIONS,
                        "a map from relation names to {id: probability} maps")
    probs: dict[str, dict[str, float]] = {}
    for rel_name, values in prob_map.items():
        at = f"{where}.relation_probabilities.{rel_name}"
        if not isinstance(values, dict):
            raise KBFormatError(at, f"must be a map from object ids to probabilities, not "
                                    f"{_show(values)}")
        if len(values) > MAX_OBJECTS:
            raise KBFormatError(at, f"{len(values)} entries, more than {MAX_OBJECTS}")
        for key, p in values.items():
            if not _id_key(key):
                raise KBFormatError(at, f"key {key!r} is not an object id (a decimal integer "
                                        f"0..{MAX_ID} without sign or leading zeros)")
            if type(p) is not float or not 0.0 <= p <= 1.0:
                _unit(p, f"{at}[\"{key}\"]")
        probs[rel_name] = {k: float(v) for k, v in values.items()}
    return KBObject(oid, name, categories, position, size, confidence), rel, probs


_ID_KEY = re.compile(r"0|[1-9][0-9]{0,9}")


def _id_key(key: str) -> bool:
    return _ID_KEY.fullmatch(key) is not None and (len(key) < 10 or int(key) <= MAX_ID)


# ---------------------------------------------------------------------- values
def _check_depth(value: Any, where: str, depth: int) -> None:
    """Containers nested more than :data:`MAX_DEPTH` deep are an error (iteratively)."""
    stack = [(value, where, depth)]
    while stack:
        v, at, d = stack.pop()
        if isinstance(v, dict | list):
            if d + 1 > MAX_DEPTH:
                raise KBFormatError(at, f"nested deeper than a knowledge base may be "
                                        f"({MAX_DEPTH} levels)")
            items = v.items() if isinstance(v, dict) else enumerate(v)
            stack.extend((c, (f"{at}.{k}" if at else str(k)) if isinstance(v, dict)
                          else f"{at}[{k}]", d + 1)
                         for k, c in items if isinstance(c, dict | list))


def _mapping(value: Any, where: str, fields: tuple[str, ...], what: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise KBFormatError(where, f"must be {what}, not {_show(value)}")
    unknown = [k for k in value if k not in fields]
    if unknown:
        raise KBFormatError(where, f"unknown field {unknown[0]!r} (allowed: "
                                   f"{', '.join(fields)})")
    return value


def _list(value: Any, where: str, limit: int, what: str) -> list[Any]:
    if not isinstance(value, list):
        raise KBFormatError(where, f"must be {what}, not {_show(value)}")
    if len(value) > limit:
        raise KBFormatError(where, f"{len(value)} entries, more than the limit of {limit}")
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _id(value: Any, where: str) -> int:
    # JSON has one number type: 4 and 4.0 are the same integer (as in JSON Schema), 4.9 and
    # "4" and true are not integers.
    if not _is_number(value) or (isinstance(value, float) and not value.is_integer()):
        raise KBFormatError(where, f"must be an integer object id, not {_show(value)}")
    if not 0 <= value <= MAX_ID:
        raise KBFormatError(where, f"object id {_show(value)} is outside 0..{MAX_ID}")
    return int(value)


def _string(value: Any, where: str, limit: int) -> str:
    if not isinstance(value, str):
        raise KBFormatError(where, f"must be a string, not {_show(value)}")
    if not 1 <= len(value) <= limit:
        raise KBFormatError(where, f"must have 1 to {limit} characters, not {len(value)}")
    return value


def _unique(values: Any, where: str) -> None:
    seen: set[Any] = set()
    for j, v in enumerate(values):
        if v in seen:
            raise KBFormatError(f"{where}[{j}]", f"{_show(v)} is listed twice")
        seen.add(v)


def _unit(value: Any, where: str) -> float:
    if not _is_number(value) or not 0.0 <= value <= 1.0:
        raise KBFormatError(where, f"must be a number in [0, 1], not {_show(value)}")
    return float(value)


def _vec3(value: Any, where: str, low: float) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise KBFormatError(where, f"must be a list of three numbers (metres), not "
                                   f"{_show(value)}")
    for j, v in enumerate(value):
        if not _is_number(v) or not math.isfinite(v) or not low <= v <= MAX_COORDINATE_M:
            raise KBFormatError(f"{where}[{j}]", f"must be a number in [{low:g}, "
                                                 f"{MAX_COORDINATE_M:g}] m, not {_show(v)}")
    return (float(value[0]), float(value[1]), float(value[2]))


def _show(value: Any) -> str:
    """A short rendering of a JSON value for messages."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return f"a list of {len(value)}" if value else "an empty list"
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, str):
        text = json.dumps(value if len(value) <= 40 else value[:37] + "...", ensure_ascii=False)
        return f"the string {text}"
    return repr(value)
