"""Table-top scenes with geometry for placement mode (tests and the benchmark, seeded).

A test fixture like :mod:`.synthetic`: each :class:`TableScene` holds the objects as
plain records (:class:`Item`: footprint, height, position, what it stands on, the shape
the simulator draws), the table, the :class:`~pipeline.planning.Workspace` and the KB
perception would build from them (``pipeline.perception.build_kb`` on the boxes).

- :func:`table1`: the paper's Table 1 scene with the simulator's sizes
  (``sim/scenes/table1.yaml``): its relations are exactly ``recordings/table1_kb.json``'s;
- :func:`greedy_trap`: five objects on a 2 x 3-cell table where the greedy baseline
  blocks itself (it puts the small blocker in the only free cell, which the large one
  needs) and an optimal plan stacks the small one instead;
- :func:`growing_table`: ``n`` objects in rows at the front of a table with free space
  behind them (the target: the object with the most transitive blockers);
- :func:`crowded_table`: the same rows on a table with almost no free space;
- :func:`no_space`, :func:`stuck_stack`: bad input (nothing can move anywhere);
- :func:`greedy_blocked`: the seeds of :func:`crowded_table` where the greedy baseline
  blocks itself; :func:`sim_scene`: a scene as the simulator's ``SceneSpec``.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pipeline.kb import KBObject, KnowledgeBase
from pipeline.perception import build_kb
from pipeline.planning import BlockingGraph, Workspace

__all__ = ["Item", "TableScene", "crowded_table", "greedy_blocked", "greedy_trap",
           "growing_table", "make_scene", "no_space", "sim_scene", "stuck_stack", "table1"]

if TYPE_CHECKING:
    from sim import SceneSpec

TABLE_Z = 0.75


@dataclass(frozen=True, slots=True)
class Item:
    id: int
    name: str
    shape: str                      # box | can | bottle (the simulator's shapes)
    size: tuple[float, float, float]
    xy: tuple[float, float]
    on: int | None = None
    categories: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class TableScene:
    items: tuple[Item, ...]
    table_x: tuple[float, float]
    table_y: tuple[float, float]
    workspace: Workspace
    kb: KnowledgeBase
    target: int
    family: str


def make_scene(items: list[Item], table_x: tuple[float, float],
               table_y: tuple[float, float], family: str = "custom",
               target: int | None = None, **workspace: object) -> TableScene:
    by_id = {i.id: i for i in items}

    def z(i: Item) -> float:
        base = TABLE_Z if i.on is None else z(by_id[i.on]) + by_id[i.on].size[2] / 2
        return base + i.size[2] / 2

    objs = [KBObject(i.id, i.name, i.categories or (i.shape,), (i.xy[0], i.xy[1], z(i)),
                     i.size)
            for i in items]
    kb = build_kb(objs)
    ws = Workspace(table_x=table_x, table_y=table_y, table_z=TABLE_Z, **workspace)  # type: ignore[arg-type]
    if target is None:
        graph = BlockingGraph.from_kb(kb)
        target = max(kb.ids, key=lambda i: (len(graph.relevant(i)), -i))
    return TableScene(tuple(items), table_x, table_y, ws, kb, target, family)


def table1() -> TableScene:
    """The paper's Table 1 on the simulator's table (0.6 x 1.0 m, centred 0.8 m ahead)."""
    items = [
        Item(1, "amsa", "bottle", (0.075, 0.075, 0.22), (0.88, 0.13), None, ("drink", "bottle")),
        Item(2, "ice tea", "box", (0.075, 0.08, 0.12), (0.88, 0.0), 3, ("drink", "box")),
        Item(3, "porridge", "can", (0.085, 0.085, 0.11), (0.88, 0.0), None, ("food", "can")),
        Item(4, "acid milk", "box", (0.07, 0.08, 0.14), (0.88, -0.13), None,
             ("drink", "box")),
        Item(5, "pretz", "box", (0.05, 0.10, 0.16), (0.68, 0.195), None, ("snack", "box")),
        Item(6, "water", "bottle", (0.075, 0.075, 0.23), (0.68, 0.065), None,
             ("drink", "bottle")),
        Item(7, "barbecue chip", "can", (0.08, 0.08, 0.18), (0.68, -0.065), None,
             ("snack", "can")),
        Item(8, "mushroom sauce", "can", (0.08, 0.08, 0.09), (0.68, -0.195), None,
             ("food", "can")),
    ]
    return make_scene(items, (0.50, 1.10), (-0.50, 0.50), "table1", target=3)


def greedy_trap() -> TableScene:
    """Target 1 (back middle) under 3 (a large box on it), behind 2 (small, in front
    of both). Free: one cell at the front right; 4 and 5 (small boxes) stand at the front
    and back left, 6 (a bottle, supports nothing) at the back right. Greedy moves 2
    first to the nearest clear place, the free cell; then 3 (too large for any top) has
    nowhere clear of 1. The optimum puts 2 on 5 and 3 in the free cell."""
    items = [
        Item(1, "target", "box", (0.08, 0.08, 0.10), (0.69, 0.0)),
        Item(2, "small", "box", (0.05, 0.05, 0.10), (0.57, 0.0)),
        Item(3, "large", "box", (0.08, 0.08, 0.08), (0.69, 0.0), on=1),
        Item(4, "back left", "box", (0.06, 0.06, 0.10), (0.69, -0.12)),
        Item(5, "front left", "box", (0.06, 0.06, 0.10), (0.575, -0.12)),
        Item(6, "bottle", "bottle", (0.07, 0.07, 0.20), (0.69, 0.12)),
    ]
    return make_scene(items, (0.50, 0.76), (-0.19, 0.19), "trap", target=1)


def _rows(n: int, seed: int, cols: int, front: float) -> list[Item]:
    rng = random.Random(seed)
    items: list[Item] = []
    pitch = 0.10   # between rows (depth)
    lateral = 0.075  # between neighbours of a row; odd rows shifted by half of it
    placed: list[Item] = []
    for k in range(n):
        r, c = divmod(k, cols)
        side = rng.choice((0.05, 0.06, 0.07))
        shift = lateral / 2 if r % 2 else 0.0
        xy = (front + 0.05 + r * pitch, (c - (cols - 1) / 2) * lateral + shift
              + rng.uniform(-0.002, 0.002))
        # about one object in six stands on a larger one of the row in front of it
        bases = [b for b in placed if b.on is None and b.size[0] > side
                 and abs(b.xy[1] - xy[1]) < 0.05 and b.id not in {i.on for i in placed}]
        if bases and rng.random() < 1 / 6:
            base = bases[-1]
            item = Item(k + 1, f"object {k + 1}", "box", (side, side, 0.08), base.xy, base.id)
        else:
            item = Item(k + 1, f"object {k + 1}", rng.choice(("box", "box", "can")),
                        (side, side, rng.choice((0.10, 0.12, 0.15))), xy)
        placed.append(item)
        items.append(item)
    return items


def _cols(n: int) -> int:
    """Up to 6 objects a row, 8 from 31 objects on (five rows stay within reach)."""
    return min(n, 6 if n <= 30 else 8)


def growing_table(n: int, seed: int = 0) -> TableScene:
    """``n`` objects in rows of up to 6 (8 from 31 objects on) from the table's front,
    0.10 m apart (0.075 m within a row, every other row shifted by half of that, so that
    each object stands laterally behind two of the row in front: blocking chains fan
    out), with at least two rows of free cells behind them and a free column at each
    side."""
    cols = _cols(n)
    rows = math.ceil(n / cols)
    front = 0.45
    items = _rows(n, seed, cols, front)
    half = cols * 0.0375 + 0.17
    return make_scene(items, (front, front + rows * 0.10 + 0.26), (-half, half),
                      f"growing {n}")


def crowded_table(n: int, seed: int = 0) -> TableScene:
    """The rows of :func:`growing_table` on a table only one narrow strip larger: few
    free cells, most put-downs land where they block something."""
    cols = _cols(n)
    rows = math.ceil(n / cols)
    front = 0.45
    items = _rows(n, seed, cols, front)
    half = cols * 0.0375 + 0.06
    return make_scene(items, (front, front + rows * 0.10 + 0.14), (-half, half),
                      f"crowded {n}")


def no_space() -> TableScene:
    """Target 1 behind 2 on a table exactly their size: no free cell at all."""
    items = [Item(1, "target", "box", (0.08, 0.08, 0.1), (0.66, 0.0)),
             Item(2, "blocker", "box", (0.08, 0.08, 0.1), (0.56, 0.0))]
    return make_scene(items, (0.51, 0.71), (-0.06, 0.06), "no space", target=1,
                      stacking=False)


def stuck_stack() -> TableScene:
    """Target 1 under 2, a box too large for any free place (the only cell beside the
    stack is too small for it, and the other object is a bottle)."""
    items = [Item(1, "target", "box", (0.10, 0.10, 0.1), (0.62, 0.0)),
             Item(2, "top", "box", (0.10, 0.10, 0.1), (0.62, 0.0), on=1),
             Item(3, "bottle", "bottle", (0.06, 0.06, 0.2), (0.62, 0.10))]
    return make_scene(items, (0.56, 0.68), (-0.06, 0.14), "stuck stack", target=1)


def greedy_blocked(n: int, count: int, seed: int = 0, tries: int = 100) -> list[int]:
    """The first ``count`` seeds from ``seed`` on (at most ``tries``) whose
    :func:`crowded_table` of ``n`` objects makes the greedy baseline block itself."""
    from pipeline.planning import (
        GreedyFailure,
        GreedyPlacementPlanner,
        PlacementGoal,
        PlacementProblem,
        PlanningError,
    )

    out: list[int] = []
    for s in range(seed, seed + tries):
        scene = crowded_table(n, s)
        try:
            problem = PlacementProblem.build(scene.kb, scene.workspace,
                                             PlacementGoal.of(scene.target))
            GreedyPlacementPlanner(scene.workspace).solve(problem)
        except GreedyFailure as err:
            if "blocked itself" in str(err):
                out.append(s)
        except PlanningError:
            continue
        if len(out) == count:
            break
    return out


def sim_scene(t: TableScene) -> SceneSpec:
    """``t`` as the simulator's ``SceneSpec`` (a table of ``t``'s extent, its objects)."""
    from sim import ObjectSpec, SceneSpec, TableSpec

    (x0, x1), (y0, y1) = t.table_x, t.table_y
    table = TableSpec(center=((x0 + x1) / 2, (y0 + y1) / 2), size=(x1 - x0, y1 - y0),
                      height=TABLE_Z, leg_size=0.03, leg_inset=0.0)
    objs = tuple(ObjectSpec(i.id, i.name, (i.shape,), i.shape, i.size, i.xy, on=i.on)
                 for i in t.items)
    return SceneSpec(t.family.replace(" ", "-"), objs, table=table)
