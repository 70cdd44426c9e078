"""Random table-top scenes from a seed: rows of catalogue objects, stacks and occlusions.

:func:`random_scene` places ``n_objects`` objects of the catalogue on the table in rows
parallel to the robot (so that neighbours in a row are "left"/"right" of each other and
objects of different rows "in front of"/"behind"), stacks some on flat-topped objects
(boxes and cans; nothing stands on a bottle), and puts some objects right behind others so
that the Kinect sees them partly occluded. Every choice is drawn from
``numpy.random.default_rng(seed)``: the same arguments give the same scene, on any
machine. The result is a validated :class:`~sim.scene.SceneSpec`.

When no table is given, a table just large enough for the objects is chosen (the default
0.6 m x 1.0 m table for up to a dozen objects), and the room grows with it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from sim.errors import SceneError
from sim.objects import CATALOGUE, ObjectModel, Shape
from sim.scene import DEFAULT_START_NS, DialogueLine, SceneSpec
from sim.world import ObjectSpec, RoomSpec, TableSpec, footprints_overlap

__all__ = ["GeneratorParams", "random_scene"]


@dataclass(frozen=True, slots=True)
class GeneratorParams:
    """Knobs of :func:`random_scene` (lengths in metres, angles in radians).

    - ``rows``: number of rows, or ``None`` for a random count that fits the table depth
      at ``min_row_spacing``;
    - ``stack_probability``: chance that an object is put on top of an earlier one;
      ``max_stack``: the most objects in one stack;
    - ``occlusion_probability``: chance that an object of a back row is put right behind
      one of a nearer row (same y, within ``occlusion_jitter``);
    - ``row_jitter``: random x offset of an object from its row line; ``yaw_jitter``: the
      largest random yaw of a box (cans and bottles are round);
    - ``edge_margin``: free border along the table edges; ``min_gap``: free space between
      neighbours; ``unique``: no catalogue object twice while the catalogue has enough.
    """

    rows: int | None = None
    min_row_spacing: float = 0.16
    stack_probability: float = 0.2
    max_stack: int = 3
    occlusion_probability: float = 0.35
    occlusion_jitter: float = 0.015
    row_jitter: float = 0.01
    yaw_jitter: float = 0.15
    edge_margin: float = 0.04
    min_gap: float = 0.01
    unique: bool = True
    attempts: int = 60

    def __post_init__(self) -> None:
        if self.rows is not None and self.rows < 1:
            raise SceneError("generator rows must be >= 1")
        for name in ("stack_probability", "occlusion_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise SceneError(f"generator {name} must be in [0, 1]")
        if self.max_stack < 1 or self.attempts < 1:
            raise SceneError("generator max_stack and attempts must be >= 1")
        for name in ("min_row_spacing", "occlusion_jitter", "row_jitter", "yaw_jitter",
                     "edge_margin", "min_gap"):
            if getattr(self, name) < 0:
                raise SceneError(f"generator {name} must be >= 0")


def _auto_table(models: Sequence[ObjectModel], p: GeneratorParams) -> TableSpec:
    """The default table, or a larger one (same near edge) whose rows hold ``models``."""
    base = TableSpec()
    need = sum(max(m.size[:2]) + 2 * p.min_gap for m in models) * 1.25  # row length, metres

    def capacity(depth: float, width: float) -> float:
        fit = max(1, int((depth - 2 * p.edge_margin) // max(p.min_row_spacing, 1e-6)))
        return (p.rows or fit) * (width - 2 * p.edge_margin)

    depth, width = base.size
    while capacity(depth, width) < need:
        if p.rows is None and depth < 2.0 and depth <= width / 2:
            depth += 0.2
        else:
            width += 0.2
    if (depth, width) == tuple(base.size):
        return base
    near = base.center[0] - base.size[0] / 2  # the robot does not move: keep the near edge
    depth, width = round(depth, 3), round(width, 3)
    return replace(base, center=(round(near + depth / 2, 4), 0.0), size=(depth, width))


def _room_for(table: TableSpec) -> RoomSpec:
    room = RoomSpec()
    (x0, x1), (y0, y1) = table.x_range, table.y_range
    (rx0, rx1), (ry0, ry1) = room.x_range, room.y_range
    if rx0 < x0 - 0.5 and x1 + 0.5 < rx1 and ry0 < y0 - 0.5 and y1 + 0.5 < ry1:
        return room
    nx0, nx1 = min(rx0, x0 - 1.0), max(rx1, x1 + 1.0)
    ny0, ny1 = min(ry0, y0 - 1.0), max(ry1, y1 + 1.0)
    return replace(room, center=((nx0 + nx1) / 2, (ny0 + ny1) / 2), size=(nx1 - nx0, ny1 - ny0))


@dataclass(slots=True)
class _Placed:
    spec: ObjectSpec
    bottom: float
    top: float
    level: int  # 0 on the table, 1 on an object on the table, ...
    row: int


def random_scene(seed: int, n_objects: int, *, name: str | None = None,
                 params: GeneratorParams | None = None, table: TableSpec | None = None,
                 catalogue: Mapping[str, ObjectModel] | None = None,
                 dialogue: Sequence[DialogueLine] = (),
                 start_ns: int = DEFAULT_START_NS) -> SceneSpec:
    """A valid random scene of ``n_objects`` catalogue objects, ids ``1..n_objects``.

    Raises :class:`SceneError` when the objects do not fit on the given table.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SceneError(f"seed must be an integer >= 0, got {seed!r}")
    if isinstance(n_objects, bool) or not isinstance(n_objects, int) or n_objects < 0:
        raise SceneError(f"n_objects must be an integer >= 0, got {n_objects!r}")
    p = params or GeneratorParams()
    cat = list((CATALOGUE if catalogue is None else catalogue).values())
    if not cat:
        raise SceneError("the catalogue is empty")
    rng = np.random.default_rng([seed, n_objects])
    models = _choose_models(cat, n_objects, p.unique, rng)
    tab = table or _auto_table(models, p)
    failure = ""
    for attempt in range(_LAYOUT_ATTEMPTS):
        layout = _layout(models, tab, p, rng)
        if isinstance(layout, tuple):
            placed, n_rows = layout
            return SceneSpec(
                name=name or f"random-{seed}-{n_objects}",
                objects=tuple(pl.spec for pl in placed), seed=seed, start_ns=start_ns,
                table=tab, room=_room_for(tab), dialogue=tuple(dialogue),
                description=f"random_scene(seed={seed}, n_objects={n_objects}), "
                            f"{n_rows} row(s)")
        failure = layout
        if table is None and attempt % 3 == 2:  # our table is too small: widen it
            tab = replace(tab, size=(tab.size[0], round(tab.size[1] * 1.15, 6)))
    raise SceneError(f"random_scene(seed={seed}): {failure}; use a larger table or fewer "
                     "objects")


_LAYOUT_ATTEMPTS = 12  # new draws three times per table size, then a wider table


def _layout(models: Sequence[ObjectModel], tab: TableSpec, p: GeneratorParams,
            rng: np.random.Generator) -> tuple[list[_Placed], int] | str:
    """Place ``models`` on ``tab``: the placed objects and the row count, or why not."""
    (x0, x1), (y0, y1) = tab.x_range, tab.y_range
    depth = x1 - x0 - 2 * p.edge_margin
    max_rows = max(1, int(depth // max(p.min_row_spacing, 1e-6)))
    if p.rows is not None:
        n_rows = p.rows
    else:  # at least as many rows as the objects need, at random up to what fits
        need = sum(max(m.size[:2]) + 2 * p.min_gap for m in models) * 1.25
        min_rows = min(max_rows, max(1, math.ceil(need / max(y1 - y0 - 2 * p.edge_margin,
                                                              1e-6))))
        n_rows = int(rng.integers(min_rows, max_rows + 1))
    spacing = depth / n_rows
    row_x = [x0 + p.edge_margin + spacing * (k + 0.5) for k in range(n_rows)]
    placed: list[_Placed] = []
    for i, model in enumerate(models):
        oid = i + 1
        spec = None
        if placed and rng.random() < p.stack_probability:
            spec = _try_stack(model, oid, placed, p, rng)
        if spec is None:
            spec = _try_table(model, oid, placed, row_x, spacing, p, rng, tab)
        if spec is None:
            return (f"cannot fit object {oid} ({model.name}) on the {tab.size[0]:.2f} x "
                    f"{tab.size[1]:.2f} m table with {len(placed)} objects already placed")
        placed.append(spec)
    return placed, n_rows


def _choose_models(cat: list[ObjectModel], n: int, unique: bool,
                   rng: np.random.Generator) -> list[ObjectModel]:
    out: list[ObjectModel] = []
    while len(out) < n:
        take = min(len(cat), n - len(out)) if unique else n - len(out)
        idx = rng.choice(len(cat), size=take, replace=not unique)
        out.extend(cat[int(k)] for k in idx)
    return out


def _yaw(model: ObjectModel, p: GeneratorParams, rng: np.random.Generator) -> float:
    if model.shape is not Shape.BOX or p.yaw_jitter == 0:
        return 0.0
    return float(rng.uniform(-p.yaw_jitter, p.yaw_jitter))


def _collides(spec: ObjectSpec, bottom: float, top: float, placed: list[_Placed],
              gap: float, ignore: int | None = None) -> bool:
    grown = replace(spec, size=(spec.size[0] + 2 * gap, spec.size[1] + 2 * gap, spec.size[2]))
    for pl in placed:
        if pl.spec.id == ignore:
            continue
        if min(top, pl.top) - max(bottom, pl.bottom) <= 0:
            continue
        if math.hypot(spec.position[0] - pl.spec.position[0],
                      spec.position[1] - pl.spec.position[1]) > (
                spec.radius + pl.spec.radius + 2 * gap):
            continue
        if footprints_overlap(grown, pl.spec):
            return True
    return False


def _fits_table(spec: ObjectSpec, tab: TableSpec, margin: float) -> bool:
    ex, ey = spec.footprint_extent()
    (x0, x1), (y0, y1) = tab.x_range, tab.y_range
    x, y = spec.position
    return (x0 + margin <= x - ex / 2 and x + ex / 2 <= x1 - margin
            and y0 + margin <= y - ey / 2 and y + ey / 2 <= y1 - margin)


def _free_positions(row: int, half_width: float, placed: list[_Placed], lo: float,
                    hi: float, gap: float) -> list[tuple[float, float]]:
    """Intervals of y where an object's centre fits in ``row`` without touching a
    neighbour (``half_width`` = half its y extent)."""
    busy = sorted((pl.spec.position[1] - pl.spec.footprint_extent()[1] / 2,
                   pl.spec.position[1] + pl.spec.footprint_extent()[1] / 2)
                  for pl in placed if pl.level == 0 and pl.row == row)
    free, cur = [], lo - half_width  # left edge of the free space so far
    for a, b in [*busy, (hi + half_width, hi + half_width)]:
        start, stop = cur + half_width + gap, a - half_width - gap
        if cur <= lo - half_width:
            start = lo
        if a >= hi + half_width:
            stop = hi
        if stop >= start:
            free.append((start, stop))
        cur = max(cur, b)
    return free


def _try_table(model: ObjectModel, oid: int, placed: list[_Placed], row_x: list[float],
               spacing: float, p: GeneratorParams, rng: np.random.Generator,
               tab: TableSpec) -> _Placed | None:
    (y0, y1) = tab.y_range
    rows = [int(r) for r in rng.permutation(len(row_x))]
    for attempt in range(p.attempts):
        row = rows[attempt % len(rows)]
        yaw = _yaw(model, p, rng)
        probe = ObjectSpec.from_model(model, oid, (row_x[row], 0.0), yaw=yaw)
        ex, ey = probe.footprint_extent()
        # Keep an object within its row's band so rows stay rows.
        jitter = min(p.row_jitter, max(0.0, (spacing - ex) / 2))
        x = row_x[row] + float(rng.uniform(-jitter, jitter))
        lo, hi = y0 + p.edge_margin + ey / 2, y1 - p.edge_margin - ey / 2
        free = _free_positions(row, ey / 2, placed, lo, hi, p.min_gap)
        if not free:
            continue
        y = None
        nearer = [pl for pl in placed if pl.level == 0 and pl.row < row]
        if nearer and rng.random() < p.occlusion_probability:
            want = nearer[int(rng.integers(0, len(nearer)))].spec.position[1] + float(
                rng.uniform(-p.occlusion_jitter, p.occlusion_jitter))
            if any(a <= want <= b for a, b in free):
                y = want
        if y is None:
            lengths = np.array([b - a for a, b in free]) + 1e-9
            a, b = free[int(rng.choice(len(free), p=lengths / lengths.sum()))]
            # Often next to a neighbour (or the edge): rows fill up without leaving gaps
            # too small for anything.
            pick = rng.random()
            y = a if pick < 0.25 else b if pick < 0.5 else float(rng.uniform(a, b))
        spec = replace(probe, position=(x, y))
        if not _fits_table(spec, tab, p.edge_margin / 2):
            continue
        bottom, top = tab.height, tab.height + model.size[2]
        if _collides(spec, bottom, top, placed, p.min_gap):
            continue
        return _Placed(spec, bottom, top, 0, row)
    return None


def _try_stack(model: ObjectModel, oid: int, placed: list[_Placed], p: GeneratorParams,
               rng: np.random.Generator) -> _Placed | None:
    supports = []
    for pl in placed:
        s = pl.spec
        if s.shape is Shape.BOTTLE or pl.level + 1 >= p.max_stack:
            continue
        if any(q.spec.on == s.id for q in placed):  # one object per support
            continue
        # the new object's footprint must not be much larger than its support's top
        if (model.size[0] * model.size[1] > 1.3 * s.size[0] * s.size[1]
                or max(model.size[:2]) > 1.5 * max(s.size[:2])):
            continue
        supports.append(pl)
    if not supports or (model.shape is Shape.BOTTLE and rng.random() < 0.7):
        return None
    sup = supports[int(rng.integers(0, len(supports)))]
    s = sup.spec
    dx, dy = (float(v) for v in rng.uniform(-0.2, 0.2, 2) * np.array(s.size[:2]) / 2)
    spec = ObjectSpec.from_model(model, oid, (s.position[0] + dx, s.position[1] + dy),
                                 yaw=_yaw(model, p, rng), on=s.id)
    bottom, top = sup.top, sup.top + model.size[2]
    if _collides(spec, bottom, top, placed, p.min_gap, ignore=s.id):
        return None
    return _Placed(spec, bottom, top, sup.level + 1, sup.row)
