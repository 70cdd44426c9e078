"""A PDDL writer for placement problems: the same problem for classical planners.

:func:`to_pddl` writes a :class:`~pipeline.planning.placement.PlacementProblem` as a
grounded STRIPS domain and problem (text; nothing is written to disk here), one action
per robot action, so that Fast Downward, pyperplan or any PDDL planner solves exactly the
problem the ASP planner solves:

- constants: one per object (``o3``) and location (``home-3``, ``cell-0-5``, ``on-5``);
- fluents: ``(at o l)``, ``(empty l)`` (no object at ``l``), ``(handempty)``,
  ``(holding o)``, ``(given o)``;
- ``grasp_o_l`` for every object and reachable location it can be at: the hand empty,
  ``(at o l)``, ``(empty b)`` for every location ``b`` that blocks ``l``; afterwards
  ``(holding o)`` and ``(empty l)``;
- ``putdown_o_l`` for every location in ``fits[o]``: ``(holding o)``, ``(empty l)``,
  ``(empty m)`` for every ``m`` conflicting with ``l``, and its support at home;
- ``give_o`` for each target with goal ``give``;
- goal: the targets given (or ``(holding t)``), and with ``restore`` every returning
  object at its home.

With ``costs`` (``:action-costs``) every action costs :data:`ACTION_COST` plus the arm's
travel to its location in millimetres, so an optimal plan has the fewest actions first
and then the shortest travel: the same lexicographic cost as the ASP planner
(:func:`cost_of` splits a total back). Without costs (pyperplan reads no action costs)
the optimum is the fewest actions. :func:`moves_from_actions` reads a plan's action
names back into moves.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from pipeline.planning.errors import PlacementError
from pipeline.planning.placed import Move, PlanCost
from pipeline.planning.placement import PlacementProblem
from pipeline.planning.plan import Goal

__all__ = ["ACTION_COST", "PddlTask", "cost_of", "moves_from_actions", "to_pddl"]

ACTION_COST = 1_000_000  # per action: more than any plan's travel in millimetres


@dataclass(frozen=True, slots=True)
class PddlTask:
    """The domain and problem texts, and what each action name means:
    ``actions[name] = (kind, object, location)`` with kind grasp, putdown or give."""

    domain: str
    problem: str
    actions: Mapping[str, tuple[str, int, str | None]]


def _name(loc: str) -> str:
    return loc.replace("(", "-").replace(")", "").replace(",", "-")


def cost_of(total: int) -> PlanCost:
    """A total action cost split into (actions, travel_mm)."""
    return PlanCost(total // ACTION_COST, total % ACTION_COST)


def to_pddl(problem: PlacementProblem, *, costs: bool = True,
            name: str = "placement") -> PddlTask:
    """``problem`` as grounded STRIPS (see the module doc)."""
    g = problem.goal
    objs = [f"o{x}" for x in problem.objects]
    locs = [_name(k) for k in problem.locations]
    acts: dict[str, tuple[str, int, str | None]] = {}
    out: list[str] = []

    def action(aname: str, pre: Iterable[str], eff: Iterable[str], cost: int) -> None:
        effects = list(eff) + ([f"(increase (total-cost) {cost})"] if costs else [])
        out.append(f"  (:action {aname}\n   :parameters ()\n"
                   f"   :precondition (and {' '.join(pre)})\n"
                   f"   :effect (and {' '.join(effects)}))")

    for x in problem.objects:
        o = f"o{x}"
        sources = sorted(set(problem.fits[x]) | {f"home({x})"})
        for src in sources:
            lc = problem.locations[src]
            if not lc.reachable:
                continue
            n = f"grasp_{o}_{_name(src)}"
            acts[n] = ("grasp", x, src)
            pre = ["(handempty)", f"(at {o} {_name(src)})"]
            pre += [f"(empty {_name(b)})" for b in problem.blocked_by.get(src, ())]
            action(n, pre, ["(not (handempty))", f"(holding {o})", f"(not (at {o} {_name(src)}))",
                            f"(empty {_name(src)})"], ACTION_COST + lc.travel_mm)
        for dest in problem.fits[x]:
            lc = problem.locations[dest]
            n = f"putdown_{o}_{_name(dest)}"
            acts[n] = ("putdown", x, dest)
            pre = [f"(holding {o})", f"(empty {_name(dest)})"]
            pre += [f"(empty {_name(m)})" for m in problem.conflicting.get(dest, ())]
            sup = problem.support.get(dest)
            if sup is not None:
                pre.append(f"(at o{sup} {_name(f'home({sup})')})")
            action(n, pre, [f"(not (holding {o}))", "(handempty)", f"(at {o} {_name(dest)})",
                            f"(not (empty {_name(dest)}))"], ACTION_COST + lc.travel_mm)
        if g.goal is Goal.GIVE and x in g.targets:
            n = f"give_{o}"
            acts[n] = ("give", x, None)
            action(n, [f"(holding {o})"], [f"(not (holding {o}))", "(handempty)",
                                           f"(given {o})"], ACTION_COST)
    req = ":strips :action-costs" if costs else ":strips"
    functions = "  (:functions (total-cost))\n" if costs else ""
    domain = (f"(define (domain {name})\n  (:requirements {req})\n"
              f"  (:constants {' '.join(objs + locs)})\n"
              "  (:predicates (at ?o ?l) (empty ?l) (handempty) (holding ?o) (given ?o))\n"
              f"{functions}" + "\n".join(out) + "\n)\n")
    occupied = {f"home({x})" for x in problem.objects}
    init = ["(handempty)"] + [f"(at o{x} {_name(f'home({x})')})" for x in problem.objects]
    init += [f"(empty {_name(k)})" for k in problem.locations if k not in occupied]
    if costs:
        init.append("(= (total-cost) 0)")
    goal = ([f"(given o{t})" for t in g.targets] if g.goal is Goal.GIVE
            else [f"(holding o{g.targets[0]})"])
    goal += [f"(at o{x} {_name(f'home({x})')})" for x in problem.returning]
    metric = "  (:metric minimize (total-cost))\n" if costs else ""
    prob = (f"(define (problem {name}-1)\n  (:domain {name})\n"
            f"  (:init {' '.join(init)})\n  (:goal (and {' '.join(goal)}))\n{metric})\n")
    return PddlTask(domain, prob, acts)


def moves_from_actions(task: PddlTask, names: Iterable[str]) -> list[Move]:
    """The moves of a plan given as action names (case-insensitive)."""
    lookup = {k.lower(): v for k, v in task.actions.items()}
    moves: list[Move] = []
    held: int | None = None
    for raw in names:
        try:
            kind, x, loc = lookup[raw.strip().strip("()").split()[0].lower()]
        except (KeyError, IndexError) as err:
            raise PlacementError(f"unknown action {raw!r} in a PDDL plan") from err
        if kind == "grasp":
            held = x
        elif kind == "putdown":
            moves.append(("move", x, loc))
            held = None
        else:
            moves.append(("fetch", x, None))
            held = None
    if held is not None:
        moves.append(("fetch", held, None))
    return moves
