"""The clingo driver: incremental (multi-shot) solving of the ASP action theory.

The program is the three files next to this module: ``theory.lp`` (the paper's action
theory, parts ``base`` and ``step(t)``), ``goal.lp`` (part ``check(t)`` with the
``#external query(t)``) and ``search.lp`` (a dominance constraint and the deterministic
tie-break). Solving follows iclingo: ground ``base``, then for ``t = 1, 2, ...`` ground
``step(t)`` and ``check(t)``, switch ``query(t)`` on and solve; the first satisfiable
horizon gives a shortest plan.

Facts computed in Python keep this fast on scenes where many objects block the target
(:mod:`.blockers`): only the target and its transitive blockers are ``movable``; solving
starts at the lower bound ``2 * blockers + 1`` (+1 to give): every horizon below it is
unsatisfiable for a reason the solver would otherwise rediscover one horizon at a time,
so steps ``1..bound`` are grounded in one call; and ``earliest(X,E)`` says from which
step ``X`` can be grasped at all (its own blockers' bound, delayed for interchangeable
objects under search control), so fewer candidates are grounded. None of these fixes
an order of actions: the solver chooses every action. A blocking cycle is found before
solving and reported.

The knowledge base and the goal go into clingo as symbols through the backend
(:func:`clingo.Function`, :func:`clingo.Number`, :func:`clingo.String`): an object name or
category is an opaque string term, never program text.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from functools import partial
from importlib import resources
from itertools import accumulate
from pathlib import Path
from typing import Any

from pipeline.kb import KnowledgeBase, Relation
from pipeline.planning.blockers import BlockingGraph
from pipeline.planning.budget import (
    BYTES_PER_UNIT,
    Deadline,
    chunked,
    ground_bounded,
    ground_units,
)
from pipeline.planning.config import PlannerConfig
from pipeline.planning.errors import (
    BlockingCycleError,
    HorizonLimitError,
    MemoryLimitError,
    PlanningError,
    PlanningTimeoutError,
    UnknownTargetError,
)
from pipeline.planning.plan import Action, Goal, Plan, SolverStats

__all__ = ["PROGRAM_FILES", "AspPlanner"]

# The ASP program, in load order. ``search.lp`` is optional (``PlannerConfig.search_control``).
PROGRAM_FILES = ("theory.lp", "goal.lp", "search.lp")

# clingo's integers are 32-bit: object ids and the heuristic's levels must fit.
_INT32 = 2**31
_MAX_LEVEL = _INT32 - 1


class AspPlanner:
    """Shortest grasp plans from clingo (see the module doc)."""

    name = "asp"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()

    def plan(self, kb: KnowledgeBase, target: int, goal: Goal = Goal.HOLD) -> Plan:
        """A shortest plan that achieves ``goal`` for ``target``.

        Raises :class:`UnknownTargetError`, :class:`BlockingCycleError`,
        :class:`HorizonLimitError`, :class:`PlanningTimeoutError` (``time_limit_s``, through
        grounding and solving) or :class:`MemoryLimitError` (the estimated ground program
        over ``memory_limit_mb``, found before it is grounded) when there is none.
        """
        import clingo

        began = time.perf_counter()  # diagnostics only (SolverStats.total_time_s)
        cfg = self.config
        deadline = Deadline.start(cfg.time_limit_s)
        goal = Goal(goal)
        if target not in kb.ids:
            raise UnknownTargetError(target, kb.ids)
        wide = [i for i in kb.ids if not -_INT32 <= i < _INT32]
        if wide:
            raise PlanningError(
                f"object ids {wide[:5]} do not fit clingo's 32-bit integers; renumber the "
                f"objects (ids between {-_INT32} and {_INT32 - 1})")
        graph = BlockingGraph.from_kb(kb)
        if cfg.detect_cycles:
            cycle = graph.find_cycle(target)
            if cycle is not None:
                reasons = tuple(
                    BlockingGraph.explain(kb, a, b)
                    for a, b in zip(cycle, (*cycle[1:], cycle[0]), strict=True))
                raise BlockingCycleError(target, cycle, reasons)
        relevant = graph.relevant(target)
        movable = sorted(relevant) if cfg.prune else sorted(kb.ids)
        bound = graph.lower_bound(target, goal)
        cap = cfg.max_horizon if cfg.max_horizon is not None else (
            2 * len(movable) + (1 if goal is Goal.GIVE else 0))
        if bound > cap:
            raise HorizonLimitError(target, cap, bound)
        # No grasp before an object's own blockers are cleared (0 everywhere without the
        # bound: the plain theory); with search control, interchangeable objects in
        # increasing id order (symmetry breaking, see search.lp).
        earliest = (graph.earliest_grasps(movable) if cfg.use_lower_bound
                    else dict.fromkeys(movable, 0))
        if cfg.search_control and cfg.break_symmetry:
            for x, k in graph.interchangeable_ranks(movable, target).items():
                earliest[x] += 2 * k
        start = bound if cfg.use_lower_bound else 0
        n_relations = len(kb.pairs(Relation.BEHIND)) + len(kb.pairs(Relation.ABOVE))
        units = ground_units(earliest.values(), n_relations, range(1, cap + 1),
                             goal is Goal.GIVE)
        total = [0, *accumulate(units)]  # total[h]: the estimate up to horizon h
        self._check_memory(target, total[start], start)

        args = ["--heuristic=Domain" if cfg.search_control else "--heuristic=Berkmin",
                f"--parallel-mode={cfg.threads}", "--stats", "--models=1", "--trans-ext=no"]
        # The program declares its inputs (#defined), so clingo's remaining messages are
        # informational (e.g. no give/1 atoms for the goal hold); they are not printed.
        ctl = clingo.Control(args, logger=lambda _code, _msg: None, message_limit=100)
        with _program_paths() as paths:
            for p in paths[:2] + (paths[2:] if cfg.search_control else ()):
                ctl.load(str(p))
        self._add_facts(ctl, kb, target, goal, movable, earliest, cap)
        ctl.ground([("base", [])])

        grounded = 0
        calls = 0
        model: list[Any] | None = None
        horizon = start
        for horizon in range(start, cap + 1):
            self._check_memory(target, total[horizon], horizon)
            new = range(grounded + 1, horizon + 1)
            steps: list[tuple[str, Sequence[Any]]] = [("step", [clingo.Number(t)]) for t in new]
            chunks = chunked(steps, units[grounded:horizon]) if steps else [[]]
            chunks[-1].append(("check", [clingo.Number(horizon)]))
            ground_bounded(ctl.ground, chunks, deadline, partial(
                PlanningTimeoutError, target, cfg.time_limit_s or 0.0, horizon, "grounding"))
            grounded = max(grounded, horizon)
            query = clingo.Function("query", [clingo.Number(horizon)])
            ctl.assign_external(query, True)
            calls += 1
            model = self._solve(ctl, target, horizon, deadline)
            if model is not None:
                break
            ctl.release_external(query)
        if model is None:
            raise HorizonLimitError(target, cap, bound)

        stats = _stats(ctl.statistics, self.name, horizon, start, len(movable), calls,
                       time.perf_counter() - began)
        return Plan.of(_decode(model), target, goal, stats)

    def _check_memory(self, target: int, units: int, horizon: int) -> None:
        limit = self.config.memory_limit_mb
        needed = units * BYTES_PER_UNIT / 2**20
        if needed > limit:
            raise MemoryLimitError(
                target, limit, needed,
                f"the ground program up to horizon {horizon} (about {units:,} "
                "candidate actions and relation instances, estimated before grounding)")

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _add_facts(ctl: Any, kb: KnowledgeBase, target: int, goal: Goal,
                   movable: list[int], earliest: dict[int, int], cap: int) -> None:
        from clingo import Function, Number, String

        def fact(name: str, *args: Any) -> None:
            backend.add_rule([backend.add_atom(Function(name, list(args)))])

        with ctl.backend() as backend:
            for o in kb.objects:
                fact("object", Number(o.id))
                fact("name", Number(o.id), String(o.name))
                for c in o.categories:
                    fact("category", Number(o.id), String(c))
            for r, x in enumerate(movable):
                fact("movable", Number(x))
                fact("rank", Number(x), Number(r))
                fact("earliest", Number(x), Number(earliest[x]))
            fact("target", Number(target))
            fact("goal", Function(goal.value))
            for rel in (Relation.BEHIND, Relation.ABOVE):
                for x, y in sorted(kb.pairs(rel)):
                    fact("init", Function(rel.value, [Number(x), Number(y)]))
            n = len(movable)
            if (cap + 1) * (n + 1) + n < _MAX_LEVEL:
                fact("levels", Number(n))
                fact("cap", Number(cap))

    def _solve(self, ctl: Any, target: int, horizon: int,
               deadline: Deadline) -> list[Any] | None:
        found: list[Any] = []

        def on_model(m: Any) -> None:
            found[:] = m.symbols(shown=True)

        left = deadline.remaining()
        if left is None:
            result = ctl.solve(on_model=on_model)
        else:
            with ctl.solve(on_model=on_model, async_=True) as handle:
                if not handle.wait(left):
                    handle.cancel()
                    raise PlanningTimeoutError(target, deadline.limit_s or 0.0, horizon)
                result = handle.get()
        return found if result.satisfiable else None


@contextmanager
def _program_paths() -> Iterator[tuple[Path, ...]]:
    with ExitStack() as stack:
        root = resources.files("pipeline.planning")
        yield tuple(stack.enter_context(resources.as_file(root / f)) for f in PROGRAM_FILES)


def _decode(symbols: list[Any]) -> list[tuple[Action, int]]:
    steps: dict[int, tuple[Action, int]] = {}
    for sym in symbols:
        if sym.name != "occurs" or len(sym.arguments) != 2:
            continue
        act, t = sym.arguments
        steps[t.number] = (Action(act.name), act.arguments[0].number)
    return [steps[t] for t in sorted(steps)]


def _stats(stats: Any, planner: str, horizon: int, start: int, movable: int,
           calls: int, total_s: float) -> SolverStats:
    accu = stats["accu"]
    solvers = accu["solving"]["solvers"]
    lp = stats["problem"]["lp"]
    return SolverStats(
        planner=planner, horizon=horizon, lower_bound=start, movable=movable,
        solver_calls=calls, models=int(accu["models"]["enumerated"]),
        atoms=int(lp["atoms"]), rules=int(lp["rules"]),
        choices=int(solvers["choices"]), conflicts=int(solvers["conflicts"]),
        solve_time_s=float(accu["times"]["solve"]), total_time_s=total_s)
