"""The geometric check of a placement plan, independent of cells and of ASP.

:func:`find_placed_violation` replays a :class:`~pipeline.planning.placed.PlacedPlan`
on the objects' boxes (the KB's positions and sizes, then the poses the steps carry) and
checks what the robot would meet, without the planner's locations:

- **reach**: every grasp and put-down pose within the workspace's reach of the shoulder;
- **no collision**: a put-down footprint on the table inside the table's edge margin
  and at least ``gap_m`` from every footprint on the table; one on a support inside the
  support's footprint and overlapping no other (a pair of objects both still at their
  original poses is the scene's own business, and an object put back at its original
  pose keeps to an object standing on an original one the clearance it had to that
  support);
- **support**: standing on the table (box bottom at the table top) or on an object that
  is on the table with nothing else on it, whose footprint holds the put-down one whole
  and whose top is the box bottom;
- **relations, re-derived**: before every grasp the spatial relations of the objects on
  the table are computed again from their boxes (:func:`~pipeline.perception.relations.
  spatial_relations`, the rule perception uses; between two objects still at their
  original poses the KB's own relations count), and nothing may be on the grasped
  object or in front of it;
- **goal**: the targets handed over (or the one target held), and with ``restore``
  every object that must return (not a target, not standing on one) at its original pose.

:func:`check_placed_plan` raises :class:`InvalidPlanError` with the same message.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pipeline.kb import KnowledgeBase, Relation
from pipeline.perception.relations import Box, spatial_relations
from pipeline.planning.errors import InvalidPlanError
from pipeline.planning.placed import PlacedPlan, PlacedStep
from pipeline.planning.plan import Action, Goal
from pipeline.planning.workspace import Workspace

__all__ = ["PlacedViolation", "check_placed_plan", "find_placed_violation"]

_TOL = 1e-6  # metres: poses are compared to this tolerance
Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class PlacedViolation:
    """The first problem: ``index`` of the step (``len(plan)`` for the goal), the check
    that failed (``reach``, ``collision``, ``table``, ``support``, ``blocked``, ``hand``,
    ``pose``, ``goal``) and why."""

    index: int
    step: PlacedStep | None
    check: str
    reason: str

    def __str__(self) -> str:
        where = f"step {self.index} {self.step}" if self.step is not None else "the end"
        return f"{where}: {self.check} violated: {self.reason}"


@dataclass(slots=True)
class _Body:
    centre: Vec3
    size: Vec3
    on: int | None
    original: bool


def _foot(b: _Body) -> tuple[float, float, float, float]:
    (x, y, _), (sx, sy, _) = b.centre, b.size
    return x - sx / 2, x + sx / 2, y - sy / 2, y + sy / 2


def _separation(a: _Body, b: _Body) -> float:
    """Planar clearance between two footprints (negative: they overlap)."""
    fa, fb = _foot(a), _foot(b)
    dx = max(fa[0] - fb[1], fb[0] - fa[1])
    dy = max(fa[2] - fb[3], fb[2] - fa[3])
    if dx < 0 and dy < 0:
        return max(dx, dy)
    return math.hypot(max(dx, 0.0), max(dy, 0.0))


def _table_z(kb: KnowledgeBase, ws: Workspace) -> float:
    if ws.table_z is not None:
        return ws.table_z
    above = {x for x, _ in kb.pairs(Relation.ABOVE)}
    return min(o.position[2] - o.size[2] / 2 for o in kb.objects  # type: ignore[index]
               if o.id not in above)


def _blockers(kb: KnowledgeBase, bodies: dict[int, _Body], x: int) -> list[int]:
    ids = sorted(bodies)
    rel = spatial_relations([Box(i, bodies[i].centre, bodies[i].size) for i in ids])
    out = set()
    for y in ids:
        if y == x:
            continue
        if bodies[x].original and bodies[y].original:
            behind = (x, y) in kb.pairs(Relation.BEHIND)
            on_top = (y, x) in kb.pairs(Relation.ABOVE)
        else:
            behind = (x, y) in rel[Relation.BEHIND]
            on_top = (y, x) in rel[Relation.ABOVE] or bodies[y].on == x
        if behind or on_top:
            out.add(y)
    return sorted(out)


def find_placed_violation(kb: KnowledgeBase, workspace: Workspace,
                          plan: PlacedPlan) -> PlacedViolation | None:
    """The first violated check of ``plan`` (see the module doc), or ``None``."""
    ws = workspace
    z0 = _table_z(kb, ws)
    above = dict(sorted(kb.pairs(Relation.ABOVE)))
    bodies: dict[int, _Body] = {}
    for o in kb.objects:
        if o.position is None or o.size is None:
            return PlacedViolation(0, None, "pose", f"object {o.id} has no geometry")
        bodies[o.id] = _Body(o.position, o.size, above.get(o.id), True)
    original = {i: (b.centre, b.on) for i, b in bodies.items()}
    held: tuple[int, _Body] | None = None
    given: list[int] = []

    def bad(i: int, s: PlacedStep, check: str, why: str) -> PlacedViolation:
        return PlacedViolation(i, s, check, why)

    for i, s in enumerate(plan.steps):
        x = s.object_id
        if plan.goal is Goal.HOLD and plan.targets and held is not None \
                and held[0] in plan.targets:
            return bad(i, s, "hand", f"the plan goes on after taking the target {held[0]}")
        if s.action is Action.GRASP:
            if held is not None:
                return bad(i, s, "hand", f"the hand already holds {held[0]}")
            if x not in bodies:
                return bad(i, s, "table", f"{x} is not on the table")
            b = bodies[x]
            if s.pose is not None and max(abs(p - q) for p, q in zip(s.pose, b.centre,
                                                                      strict=True)) > _TOL:
                return bad(i, s, "pose", f"{x} is at {_fmt(b.centre)}, not {_fmt(s.pose)}")
            if not ws.within_reach(b.centre[:2]):
                return bad(i, s, "reach", _reach(ws, x, b.centre))
            blockers = _blockers(kb, bodies, x)
            if blockers:
                return bad(i, s, "blocked", f"{', '.join(map(str, blockers))} "
                           f"{'is' if len(blockers) == 1 else 'are'} on or in front of {x} "
                           "(relations re-derived from the boxes)")
            held = (x, bodies.pop(x))
            continue
        if held is None or held[0] != x:
            return bad(i, s, "hand", f"the hand holds {'nothing' if held is None else held[0]}"
                       f", not {x}")
        if s.action is Action.GIVE:
            if x not in plan.targets:
                return bad(i, s, "goal", f"only a target is handed over, not {x}")
            given.append(x)
            held = None
            continue
        if s.pose is None:
            return bad(i, s, "pose", f"the put-down of {x} has no pose")
        body = _Body(s.pose, held[1].size, s.support,
                     (s.pose, s.support) == original[x]
                     or (_close(s.pose, original[x][0]) and s.support == original[x][1]))
        why = _put_problem(ws, z0, bodies, x, body)
        if why is not None:
            return bad(i, s, *why)
        bodies[x] = body
        held = None
    end = len(plan.steps)
    if plan.goal is Goal.HOLD:
        if held is None or held[0] not in plan.targets:
            return PlacedViolation(end, None, "goal", f"the robot does not hold the target "
                                   f"{plan.targets[0]} at the end")
    else:
        missing = sorted(set(plan.targets) - set(given))
        if missing:
            return PlacedViolation(end, None, "goal", f"targets {missing} are not handed over")
    if plan.restore:
        gone = set(plan.targets)
        for x in sorted(original):
            chain: set[int] = set()
            cur: int | None = x
            while cur is not None and cur not in chain:
                chain.add(cur)
                cur = above.get(cur)
            if chain & gone:
                continue
            back = bodies.get(x)
            if back is None or not back.original:
                return PlacedViolation(end, None, "goal", f"{x} is not back at its place "
                                       f"{_fmt(original[x][0])}")
    return None


def _put_problem(ws: Workspace, z0: float, bodies: dict[int, _Body], x: int,
                 body: _Body) -> tuple[str, str] | None:
    (px, py, pz), sz = body.centre, body.size[2]
    if not ws.within_reach((px, py)):
        return "reach", _reach(ws, x, body.centre)
    f = _foot(body)
    if body.on is None:
        if not body.original and (
                f[0] < ws.table_x[0] + ws.edge_m - _TOL or f[1] > ws.table_x[1] - ws.edge_m + _TOL
                or f[2] < ws.table_y[0] + ws.edge_m - _TOL
                or f[3] > ws.table_y[1] - ws.edge_m + _TOL):
            return "table", f"{x}'s footprint {_fmt(f)} leaves the table's edge margin"
        if abs(pz - sz / 2 - z0) > _TOL:
            return "support", f"{x}'s bottom at {pz - sz / 2:.3f} m is not on the table top " \
                              f"at {z0:.3f} m"
    else:
        base = bodies.get(body.on)
        if base is None:
            return "support", f"{x} would stand on {body.on}, which is not on the table"
        if any(b.on == body.on for b in bodies.values()):
            return "support", f"something already stands on {body.on}"
        fb = _foot(base)
        if f[0] < fb[0] - _TOL or f[1] > fb[1] + _TOL or f[2] < fb[2] - _TOL \
                or f[3] > fb[3] + _TOL:
            return "support", f"{body.on}'s top does not hold {x}'s footprint whole"
        if abs(pz - sz / 2 - (base.centre[2] + base.size[2] / 2)) > _TOL:
            return "support", f"{x}'s bottom is not on {body.on}'s top"
    for y, other in bodies.items():
        if y == body.on or other.on == x:
            continue
        if body.original and other.original:
            continue
        clearance = _separation(body, other)
        # On the table: the gap to everything. On a support: inside its footprint, so
        # only an overlap can touch (the support keeps its own distance to the others).
        need = ws.gap_m if body.on is None else 0.0
        base = bodies.get(other.on) if other.on is not None else None
        if body.original and base is not None and base.original:
            # back at its original pose beside an object standing on an original one:
            # as close as it stood to that support (the object on it is inside it)
            need = min(need, max(0.0, _separation(body, base)))
        if clearance < need - _TOL:
            return "collision", (f"{x} would be {clearance:.3f} m from {y} (at least "
                                 f"{need:g} m of clearance)")
    return None


def _close(a: Vec3, b: Vec3) -> bool:
    return max(abs(p - q) for p, q in zip(a, b, strict=True)) <= _TOL


def _reach(ws: Workspace, x: int, p: Vec3) -> str:
    return (f"{x} at {_fmt(p)} is {ws.reach(p[:2]):.3f} m from the shoulder, outside "
            f"{ws.reach_min_m:g} to {ws.reach_max_m:g} m")


def _fmt(v: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{c:.3f}" for c in v) + ")"


def check_placed_plan(kb: KnowledgeBase, workspace: Workspace, plan: PlacedPlan) -> None:
    """Raise :class:`InvalidPlanError` unless ``plan`` passes every check."""
    bad = find_placed_violation(kb, workspace, plan)
    if bad is not None:
        raise InvalidPlanError(f"invalid placement plan ({plan}): {bad}")
