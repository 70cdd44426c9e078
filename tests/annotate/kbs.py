"""Random knowledge bases made directly with :mod:`pipeline.kb` (no simulator), for tests.

Objects stand in two or three rows on a grid; a few are stacked. Relations follow the
design's gated rule on the grid: left/right within a row (larger column = left),
front/behind within a column (smaller row = front), above/below within a stack.
"""

from __future__ import annotations

import random

from pipeline.kb import KBObject, KnowledgeBase, Relation

CATALOGUE = (
    ("amsa", ("drink", "bottle")), ("ice tea", ("drink", "box")),
    ("porridge", ("food", "can")), ("acid milk", ("drink", "box")),
    ("pretz", ("snack", "box")), ("water", ("drink", "bottle")),
    ("barbecue chip", ("snack", "can")), ("mushroom sauce", ("food", "can")),
    ("coke", ("drink", "can")), ("cookies", ("snack", "box")), ("cereal", ("food", "box")),
)


def random_kb(seed: int, n_objects: int = 8) -> KnowledgeBase:
    rng = random.Random(seed)
    cells = [(r, c) for r in range(3) for c in range(6)]
    rng.shuffle(cells)
    objects: list[KBObject] = []
    place: dict[int, tuple[int, int, int]] = {}
    for i in range(1, n_objects + 1):
        name, cats = rng.choice(CATALOGUE)
        if objects and rng.random() < 0.2:  # stack on an earlier object
            below = rng.choice(objects).id
            r, c, lvl = place[below]
            if any(p == (r, c, lvl + 1) for p in place.values()):
                r, c = cells.pop()
                lvl = -1
        else:
            r, c = cells.pop()
            lvl = -1
        place[i] = (r, c, lvl + 1)
        objects.append(KBObject(i, name, cats))
    rel: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    for a, (ra, ca, la) in place.items():
        for b, (rb, cb, lb) in place.items():
            if a == b:
                continue
            if ra == rb and ca > cb:
                rel[Relation.LEFT].append((a, b))
            if ca == cb and ra < rb:
                rel[Relation.FRONT].append((a, b))
            if (ra, ca) == (rb, cb) and la > lb:
                rel[Relation.ABOVE].append((a, b))
    return KnowledgeBase.create(objects, rel)
