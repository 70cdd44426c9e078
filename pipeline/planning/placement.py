"""Placement mode's problem: where each object can be put, and what blocks what there.

:meth:`PlacementProblem.build` turns a knowledge base with geometry (every object's
``position`` and ``size``), a :class:`~pipeline.planning.workspace.Workspace` and a goal
into the static facts every placement planner reads (the ASP driver, the greedy
baseline, the PDDL writer), so that they all solve the same problem:

- **locations**: ``home(X)``, the object's original place (its KB footprint, on what it
  stood on); ``cell(I,J)``, a square cell of the workspace's grid (a put-down object is
  centred in it); ``on(Y)``, the top of object ``Y`` while ``Y`` stands at its home
  (on the table: stacks grow one level at a time);
- ``fits[X]``: where ``X`` may be put down: a cell its footprint fits with the gap on
  every side; its own home; the top of an object ``Y`` whose footprint holds ``X``'s
  (stacking); each within the arm's reach;
- ``blocks``: ``(a, b)`` when an object at ``a`` blocks one at ``b``. Between two
  homes, the KB's relations (``behind``, ``above``: perception's truth). Otherwise by
  perception's gated rule (``pipeline.perception.relations``, margin 0): ``a`` is in front
  of ``b`` when the two footprints overlap laterally (y) and ``a``'s centre is nearer
  (smaller x). A cell counts with its whole extent, ``on(Y)`` with ``Y``'s footprint (the
  object on it is no wider), so the planner's relations include every relation the
  geometry of the real object gives: a plan valid here is valid there;
- ``conflicts``: location pairs that cannot both be occupied (a cell overlapping a
  home's footprint grown by the gap; ``on(Y)`` and the home of an object that stood on
  ``Y``);
- ``support[L] = Y``: ``L`` is only usable while ``Y`` stands at its home;
- ``travel_mm[L]``: the arm's travel to grasp or put down at ``L``: the planar distance
  from the shoulder to the location's centre, in millimetres (the arm starts every
  grasp and put-down from its rest pose).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

from pipeline.kb import KBObject, KnowledgeBase, Relation
from pipeline.planning.blockers import BlockingGraph
from pipeline.planning.errors import (
    NoFreeSpaceError,
    PlacementError,
    UnknownTargetError,
    UnreachableError,
)
from pipeline.planning.plan import Goal
from pipeline.planning.workspace import Workspace

__all__ = ["Location", "LocationKind", "PlacementGoal", "PlacementProblem", "Rect"]

Rect = tuple[float, float, float, float]   # x0, x1, y0, y1 (metres)
_EPS = 1e-9


class LocationKind(StrEnum):
    HOME = "home"
    CELL = "cell"
    ON = "on"


@dataclass(frozen=True, slots=True)
class Location:
    """A place an object can be: ``key`` is its ASP / PDDL name (``home(3)``,
    ``cell(0,4)``, ``on(5)``); ``rect`` the footprint it reserves; ``centre`` where an
    object put there is centred; ``owner`` the object of a home or of a top."""

    key: str
    kind: LocationKind
    rect: Rect
    centre: tuple[float, float]
    travel_mm: int
    reachable: bool
    owner: int | None = None
    index: tuple[int, int] | None = None


@dataclass(frozen=True, slots=True)
class PlacementGoal:
    """What the plan achieves: ``targets`` handed over in any order (``Goal.GIVE``), or the
    one target held (``Goal.HOLD``); with ``restore``, every other object is back at its
    original place at the end."""

    targets: tuple[int, ...]
    goal: Goal = Goal.HOLD
    restore: bool = False

    def __post_init__(self) -> None:
        targets = tuple(int(t) for t in self.targets)
        object.__setattr__(self, "targets", targets)
        object.__setattr__(self, "goal", Goal(self.goal))
        if not targets:
            raise PlacementError("a placement goal needs at least one target")
        if len(set(targets)) != len(targets):
            raise PlacementError(f"targets {list(targets)} name an object twice")
        if self.goal is Goal.HOLD and len(targets) > 1:
            raise PlacementError(
                f"the robot holds one object at a time: goal 'hold' takes one target, not "
                f"{len(targets)} ({list(targets)}); use goal 'give' to hand them over")

    @classmethod
    def of(cls, targets: int | Iterable[int], goal: Goal | str = Goal.HOLD,
           restore: bool = False) -> PlacementGoal:
        ts = (targets,) if isinstance(targets, int) else tuple(targets)
        return cls(ts, Goal(goal), restore)


def _index(pairs: Iterable[tuple[str, str]], by: int) -> Mapping[str, tuple[str, ...]]:
    out: dict[str, list[str]] = {}
    for p in sorted(pairs):
        out.setdefault(p[by], []).append(p[1 - by])
    return MappingProxyType({k: tuple(v) for k, v in out.items()})


def _blocked_by(graph: BlockingGraph, x: int) -> set[int]:
    """The objects ``x`` blocks, directly or through others."""
    up: dict[int, set[int]] = {}
    for y, bs in graph.blockers.items():
        for b in bs:
            up.setdefault(b, set()).add(y)
    seen: set[int] = set()
    todo = [x]
    while todo:
        for y in up.get(todo.pop(), ()):
            if y not in seen:
                seen.add(y)
                todo.append(y)
    return seen


def _overlap(a0: float, a1: float, b0: float, b1: float) -> float:
    return min(a1, b1) - max(a0, b0)


def _size(o: KBObject) -> tuple[float, float, float]:
    assert o.size is not None
    return o.size


def _footprint(o: KBObject) -> Rect:
    assert o.position is not None and o.size is not None
    (x, y, _), (sx, sy, _) = o.position, o.size
    return (x - sx / 2, x + sx / 2, y - sy / 2, y + sy / 2)


def _in_front(a: Rect, b: Rect) -> bool:
    """Perception's gated front relation (margin 0): lateral overlap, ``a`` nearer."""
    return (_overlap(a[2], a[3], b[2], b[3]) > _EPS
            and (a[0] + a[1]) / 2 < (b[0] + b[1]) / 2 - _EPS)


@dataclass(frozen=True, slots=True)
class PlacementProblem:
    """The static facts of one placement problem (see the module doc)."""

    kb: KnowledgeBase
    workspace: Workspace
    goal: PlacementGoal
    table_z: float
    locations: Mapping[str, Location]
    fits: Mapping[int, tuple[str, ...]]
    blocks: frozenset[tuple[str, str]]
    conflicts: frozenset[tuple[str, str]]
    support: Mapping[str, int]
    blocked_by: Mapping[str, tuple[str, ...]]
    conflicting: Mapping[str, tuple[str, ...]]

    @property
    def objects(self) -> tuple[int, ...]:
        return self.kb.ids

    @property
    def returning(self) -> tuple[int, ...]:
        """With ``restore``: the objects that must be back at their homes at the end:
        every object but the targets and those that stood (directly or through a stack)
        on a target, whose place leaves with it."""
        if not self.goal.restore:
            return ()
        gone = set(self.goal.targets)
        out = []
        for x in self.objects:
            y: int | None = x
            chain = set()
            while y is not None and y not in chain:
                chain.add(y)
                y = self.support.get(f"home({y})")
            if not chain & gone:
                out.append(x)
        return tuple(out)

    def lower_bound(self) -> int:
        """Fewest primitive actions of any plan: each initial transitive blocker of a
        target is grasped and put down (and, restoring, grasped and put back), each
        target grasped (and handed over)."""
        graph = BlockingGraph.from_kb(self.kb)
        needed: set[int] = set()
        for t in self.goal.targets:
            needed |= graph.relevant(t)
        blockers = needed - set(self.goal.targets)
        back = len(blockers & set(self.returning))
        per_target = 2 if self.goal.goal is Goal.GIVE else 1
        return 2 * (len(blockers) + back) + per_target * len(self.goal.targets)

    # ------------------------------------------------------------------ building
    @classmethod
    def build(cls, kb: KnowledgeBase, workspace: Workspace,
              goal: PlacementGoal) -> PlacementProblem:
        """The facts of ``goal`` on ``kb`` in ``workspace``.

        Raises :class:`PlacementError` (an object without geometry),
        :class:`UnknownTargetError`, :class:`UnreachableError` (a target or one of its
        blockers outside the arm's reach) or :class:`NoFreeSpaceError` (an object that
        must move has nowhere to go) before any search.
        """
        for t in goal.targets:
            if t not in kb.ids:
                raise UnknownTargetError(t, kb.ids)
        missing = [o for o in kb.objects if o.position is None or o.size is None]
        if missing:
            o = missing[0]
            raise PlacementError(
                f"placement mode needs every object's position and size; object {o.id} "
                f"({o.name!r}) has none ({len(missing)} object"
                f"{'' if len(missing) == 1 else 's'} without geometry): use a KB built by "
                "perception or plan in the paper's mode")
        ws = workspace
        objs = {o.id: o for o in kb.objects}
        feet = {i: _footprint(o) for i, o in objs.items()}
        above = kb.pairs(Relation.ABOVE)
        under = {x: y for x, y in sorted(above)
                 if _overlap(*feet[x][:2], *feet[y][:2]) > _EPS
                 and _overlap(*feet[x][2:], *feet[y][2:]) > _EPS}
        table_z = ws.table_z if ws.table_z is not None else min(
            objs[i].position[2] - objs[i].size[2] / 2  # type: ignore[index]
            for i in objs if i not in under)

        def loc(key: str, kind: LocationKind, rect: Rect, owner: int | None = None,
                index: tuple[int, int] | None = None) -> Location:
            centre = ((rect[0] + rect[1]) / 2, (rect[2] + rect[3]) / 2)
            return Location(key, kind, rect, centre, round(ws.reach(centre) * 1000),
                            ws.within_reach(centre), owner, index)

        locs: dict[str, Location] = {}
        for i in objs:
            locs[f"home({i})"] = loc(f"home({i})", LocationKind.HOME, feet[i], i)
        nx, ny = ws.grid_shape
        half = ws.cell_m / 2
        for ci in range(nx):
            for cj in range(ny):
                cx, cy = ws.cell_centre(ci, cj)
                key = f"cell({ci},{cj})"
                locs[key] = loc(key, LocationKind.CELL, (cx - half, cx + half, cy - half,
                                                         cy + half), None, (ci, cj))
        if ws.stacking:
            for i in objs:
                # a top holds an object only on one level: its owner stands on the table
                if set(objs[i].categories) & set(ws.unstackable) or i in under:
                    continue
                locs[f"on({i})"] = loc(f"on({i})", LocationKind.ON, feet[i], i)

        support = {f"home({x})": y for x, y in under.items()}
        support.update({lc.key: lc.owner for lc in locs.values()
                        if lc.kind is LocationKind.ON and lc.owner is not None})
        fits: dict[int, tuple[str, ...]] = {}
        limit = ws.cell_m - 2 * ws.gap_m + _EPS
        for i, o in objs.items():
            sx, sy = o.size[0], o.size[1]  # type: ignore[index]
            out = [f"home({i})"] if locs[f"home({i})"].reachable else []
            for key, lc in locs.items():
                if not lc.reachable:
                    continue
                cell = lc.kind is LocationKind.CELL and sx <= limit and sy <= limit
                # (on the object it stood on, it is at home: that place is home(i))
                top = (lc.kind is LocationKind.ON and lc.owner is not None
                       and lc.owner != i and under.get(i) != lc.owner
                       and sx <= _size(objs[lc.owner])[0] + _EPS
                       and sy <= _size(objs[lc.owner])[1] + _EPS)
                if cell or top:
                    out.append(key)
            fits[i] = tuple(out)

        # Blocking: homes by the KB, the rest by geometry (a top as its support's home).
        def base(key: str) -> str:
            lc = locs[key]
            return f"home({lc.owner})" if lc.kind is LocationKind.ON else key

        kb_blocks = ({(f"home({y})", f"home({x})") for x, y in kb.pairs(Relation.BEHIND)}
                     | {(f"home({x})", f"home({y})") for x, y in above})
        blocks: set[tuple[str, str]] = set()
        keys = list(locs)
        for a in keys:
            for b in keys:
                if a == b:
                    continue
                ba, bb = base(a), base(b)
                if ba == bb:
                    if locs[a].kind is LocationKind.ON and b == ba:
                        blocks.add((a, b))  # an object on Y blocks Y
                    continue
                if locs[ba].kind is LocationKind.HOME and locs[bb].kind is LocationKind.HOME:
                    if (ba, bb) in kb_blocks:
                        blocks.add((a, b))
                elif _in_front(locs[ba].rect, locs[bb].rect):
                    blocks.add((a, b))
        conflicts: set[tuple[str, str]] = set()
        g = ws.gap_m
        for i in objs:
            x0, x1, y0, y1 = feet[i]
            for key, lc in locs.items():
                if lc.kind is LocationKind.CELL:
                    r = lc.rect
                    if (_overlap(x0 - g, x1 + g, r[0], r[1]) > _EPS
                            and _overlap(y0 - g, y1 + g, r[2], r[3]) > _EPS):
                        conflicts |= {(key, f"home({i})"), (f"home({i})", key)}
        for x, y in under.items():
            if f"on({y})" in locs:
                conflicts |= {(f"on({y})", f"home({x})"), (f"home({x})", f"on({y})")}
        problem = cls(kb, ws, goal, table_z, MappingProxyType(locs),
                      MappingProxyType(fits), frozenset(blocks), frozenset(conflicts),
                      MappingProxyType(support), _index(blocks, 1), _index(conflicts, 0))
        problem._check_solvable_locally()
        return problem

    def _check_solvable_locally(self) -> None:
        """Necessary conditions, each with its own reason: every target and initial
        blocker reachable, and every initial blocker with somewhere to go."""
        graph = BlockingGraph.from_kb(self.kb)
        for t in self.goal.targets:
            home = self.locations[f"home({t})"]
            if not home.reachable:
                raise UnreachableError(self._reach_reason(t, "the target"))
        for t in self.goal.targets:
            for b in sorted(graph.relevant(t) - set(self.goal.targets)):
                if not self.locations[f"home({b})"].reachable:
                    raise UnreachableError(self._reach_reason(b, f"{b}, which blocks {t},"))
                # Everything b blocks, directly or through others, still stands at its
                # home when b first moves: b's first destination must not overlap them.
                stay = {f"home({y})" for y in _blocked_by(graph, b)}
                away = [k for k in self.fits[b] if k != f"home({b})" and k not in stay
                        and not stay & set(self.conflicting.get(k, ()))]
                if not away:
                    raise NoFreeSpaceError(self._space_reason(b, t))

    def _reach_reason(self, x: int, who: str) -> str:
        ws = self.workspace
        o = self.kb.object(x)
        d = ws.reach(self.locations[f"home({x})"].centre)
        return (f"{who} {x} ({o.name!r}) is {d:.2f} m from the arm's shoulder at "
                f"({ws.robot_xy[0]:g}, {ws.robot_xy[1]:g}), outside its reach of "
                f"{ws.reach_min_m:g} to {ws.reach_max_m:g} m; move the robot closer")

    def _space_reason(self, x: int, target: int) -> str:
        ws = self.workspace
        o = self.kb.object(x)
        sx, sy = o.size[0], o.size[1]  # type: ignore[index]
        nx, ny = ws.grid_shape
        cells = sum(1 for lc in self.locations.values() if lc.kind is LocationKind.CELL
                    and lc.reachable)
        stacked = ", and no object's top can hold it" if ws.stacking else ""
        return (f"no plan for {target}: {x} ({o.name!r}, footprint {sx:.3f} x {sy:.3f} m) "
                f"must be moved but has nowhere to go: none of the {nx * ny} cells of "
                f"{ws.cell_m:g} m ({cells} within reach) holds it with {ws.gap_m:g} m of "
                f"clearance away from the objects it stands on or in front of{stacked}; "
                "give the table's extent, larger cells or another robot pose")
