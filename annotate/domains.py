"""Object domains beyond the table-top kitchen set, for transfer experiments (issue 14).

A domain is data (``annotate/domains/<name>.yaml``, format ``kejia.domain/1``): its
categories and its object names with their categories. :func:`domain_lexicon` makes a
seed lexicon of the minimal seed's function words (its determiners and grammar rules,
none of its nouns) plus one noun entry per category and object name (singular and
plural), and :func:`domain_kbs` random knowledge bases of the domain's objects: objects
at the cells of a grid of rows and columns, a few stacked, the relations read off the
grid (left/right within a row, front/behind within a column, above/below within a
stack), as a perception would give them. Nothing assumes a table top: the KB categories
are the domain's own.
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from typing import Any

from annotate.errors import AnnotateError
from annotate.phrasings import plural_form
from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.language import Lexicon, format_lf, parse_lf, predicate_name

__all__ = ["DOMAIN_FORMAT", "Domain", "DomainError", "domain_kbs", "domain_lexicon",
           "load_domain"]

DOMAIN_FORMAT = "kejia.domain/1"
_GRID_ROWS = 3
_GRID_COLUMNS = 6
_STACK_RATE = 0.15  # share of objects placed on an earlier one
_OBJECT = "lambda x. object(x)"


class DomainError(AnnotateError):
    """A domain file is malformed (the message names the file and the field)."""


@dataclass(frozen=True, slots=True)
class Domain:
    name: str
    categories: tuple[str, ...]
    objects: tuple[tuple[str, tuple[str, ...]], ...]  # (name, categories)

    @classmethod
    def from_json_dict(cls, data: Any, where: str) -> Domain:
        if not isinstance(data, Mapping) or data.get("format") != DOMAIN_FORMAT:
            raise DomainError(f"{where}: not a domain (expected format {DOMAIN_FORMAT!r})")
        cats = data.get("categories")
        objs = data.get("objects")
        if not isinstance(cats, list) or not all(isinstance(c, str) for c in cats):
            raise DomainError(f"{where}: field 'categories' must be a list of names")
        if not isinstance(objs, Mapping) or not objs:
            raise DomainError(f"{where}: field 'objects' must map names to categories")
        out = []
        for name, oc in objs.items():
            if not isinstance(oc, list) or not set(oc) <= set(cats):
                raise DomainError(f"{where}: object {name!r}: categories {oc!r} must be a "
                                  f"list of the domain's categories {cats}")
            out.append((str(name), tuple(oc)))
        return cls(str(data.get("name", where)), tuple(cats), tuple(out))


def load_domain(name: str) -> Domain:
    """The shipped domain ``name`` (``annotate/domains/<name>.yaml``)."""
    import yaml

    where = f"annotate/domains/{name}.yaml"
    try:
        text = resources.files("annotate").joinpath(f"domains/{name}.yaml").read_text(
            encoding="utf-8")
    except (FileNotFoundError, OSError) as err:
        raise DomainError(f"{where}: no such domain") from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise DomainError(f"{where}: not valid YAML: {err}") from err
    return Domain.from_json_dict(data, where)


def domain_lexicon(domain: Domain, function_words: Lexicon) -> Lexicon:
    """``function_words``' entries without nouns (category ``N``) but ``object`` (every
    object, whatever the domain), plus the domain's nouns."""
    keep = [e for e in function_words.unique_entries()
            if str(e.category) != "N" or format_lf(e.semantics) == _OBJECT]
    lines = []
    for word in [*domain.categories, *(n for n, _ in domain.objects)]:
        forms = dict.fromkeys([word, plural_form(word)])
        sem = format_lf(parse_lf(f"lambda x. {predicate_name(word)}(x)"))
        lines.append(f"{' | '.join(forms)} := N : {sem}")
    rules = [ln for ln in function_words.dumps().splitlines() if ln.startswith("rule ")]
    base = Lexicon.loads("\n".join([*rules, *lines]), source="seed", name=domain.name)
    return base.with_entries(keep)


def domain_kbs(domain: Domain, n_scenes: int, seed: int = 0, min_objects: int = 6,
               max_objects: int = 10) -> Iterator[tuple[str, KnowledgeBase]]:
    """``(scene_id, kb)`` of ``n_scenes`` random grid scenes; deterministic in ``seed``."""
    if not 1 <= min_objects <= max_objects <= _GRID_ROWS * _GRID_COLUMNS:
        raise DomainError(f"need 1 <= min_objects <= max_objects <= "
                          f"{_GRID_ROWS * _GRID_COLUMNS}, got {min_objects}..{max_objects}")
    for i in range(n_scenes):
        rng = random.Random(f"kejia.domain/{domain.name}/{seed}/{i}")
        cells = [(r, c) for r in range(_GRID_ROWS) for c in range(_GRID_COLUMNS)]
        rng.shuffle(cells)
        place: dict[int, tuple[int, int, int]] = {}
        objects = []
        for oid in range(1, rng.randint(min_objects, max_objects) + 1):
            name, cats = rng.choice(domain.objects)
            if place and rng.random() < _STACK_RATE:
                r, c, _ = place[rng.choice(sorted(place))]
                top = max(lv for (rr, cc, lv) in place.values() if (rr, cc) == (r, c))
                place[oid] = (r, c, top + 1)
            else:
                r, c = cells.pop()
                place[oid] = (r, c, 0)
            objects.append(KBObject(oid, name, cats))
        rel: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
        for a, (ra, ca, la) in place.items():
            for b, (rb, cb, lb) in place.items():
                if a == b:
                    continue
                if ra == rb and ca > cb and la == lb == 0:
                    rel[Relation.LEFT].append((a, b))
                if ca == cb and ra < rb and la == lb == 0:
                    rel[Relation.FRONT].append((a, b))
                if (ra, ca) == (rb, cb) and la > lb:
                    rel[Relation.ABOVE].append((a, b))
        yield f"{domain.name}-{seed}-{i:04d}", KnowledgeBase.create(objects, rel)
