"""External classical planners on placement problems written by ``pipeline.planning.pddl``.

A test and benchmark helper (the pipeline itself runs no external planner and writes no
files):

- Fast Downward as shipped by the ``up-fast-downward`` wheel (dev extras, with
  ``unified-planning``): ``fd-opt`` is A* with LM-cut (optimal), ``lama`` LAMA's first
  plan (``--alias lama-first``). :func:`solve_fd` runs the wheel's Fast Downward driver on
  the PDDL writer's files with its own time and memory limits (``via="driver"``, the
  default), or goes through Unified Planning's ``OneshotPlanner`` (``via="up"``: UP parses
  the PDDL text first, which takes over a minute for the grounded Table 1 problem, so the
  benchmark uses the driver; the search is the same engine);
- pyperplan (A* with LM-cut on the cost-free encoding: fewest actions).

Each returns a :class:`Result` with the placed plan (or ``None``), the status and the
wall time.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from pipeline.planning.pddl import moves_from_actions, to_pddl
from pipeline.planning.placed import PlacedPlan, placed_plan
from pipeline.planning.placement import PlacementProblem

__all__ = ["FD_ENGINES", "Result", "fd_available", "solve_fd", "solve_pyperplan"]

FD_ENGINES = {"fd-opt": "fast-downward-opt", "lama": "fast-downward"}


@dataclass(frozen=True, slots=True)
class Result:
    plan: PlacedPlan | None
    status: str
    seconds: float
    optimal: bool = False


def fd_available() -> bool:
    try:
        import unified_planning.shortcuts as up  # noqa: F401
        import up_fast_downward  # noqa: F401
    except ImportError:
        return False
    return True


# (driver options before the files, search options after them)
_FD_ARGS = {"fd-opt": ([], ["--search", "astar(lmcut())"]), "lama": (["--alias", "lama-first"], [])}


def solve_fd(problem: PlacementProblem, engine: str = "fd-opt", time_limit_s: float = 60.0,
             memory_limit_mb: int = 2048, via: str = "driver") -> Result:
    """Fast Downward (``fd-opt`` or ``lama``), see the module doc."""
    if via == "up":
        return _solve_fd_up(problem, engine, time_limit_s)
    import up_fast_downward

    driver = Path(up_fast_downward.__file__).parent / "downward" / "fast-downward.py"
    task = to_pddl(problem)
    began = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "domain.pddl").write_text(task.domain)
        Path(tmp, "problem.pddl").write_text(task.problem)
        before, after = _FD_ARGS[engine]
        cmd = [sys.executable, str(driver), *before,
               "--overall-time-limit", f"{max(1, math.ceil(time_limit_s))}s",
               "--overall-memory-limit", f"{memory_limit_mb}M", "domain.pddl", "problem.pddl",
               *after]
        try:
            done = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True,
                                  timeout=time_limit_s + 30)
        except subprocess.TimeoutExpired:
            return Result(None, "timeout", time.perf_counter() - began)
        plan_file = Path(tmp, "sas_plan")
        seconds = time.perf_counter() - began
        if not plan_file.exists():
            status = {23: "timeout", 22: "memory", 12: "unsolvable", 11: "unsolvable"}.get(
                done.returncode, f"exit {done.returncode}")
            return Result(None, status, seconds)
        names = [ln for ln in plan_file.read_text().splitlines()
                 if ln.strip() and not ln.startswith(";")]
    plan = placed_plan(problem, moves_from_actions(task, names))
    return Result(plan, "solved", seconds, engine == "fd-opt")


def _solve_fd_up(problem: PlacementProblem, engine: str, time_limit_s: float) -> Result:
    import unified_planning.shortcuts as up
    from unified_planning.engines import PlanGenerationResultStatus as S
    from unified_planning.io import PDDLReader

    up.get_environment().credits_stream = None
    began = time.perf_counter()
    task = to_pddl(problem)
    parsed = PDDLReader().parse_problem_string(task.domain, task.problem)
    with up.OneshotPlanner(name=FD_ENGINES[engine]) as planner:
        res = planner.solve(parsed, timeout=time_limit_s)
    seconds = time.perf_counter() - began
    if res.plan is None:
        return Result(None, res.status.name.lower(), seconds)
    names = [a.action.name for a in res.plan.actions]
    plan = placed_plan(problem, moves_from_actions(task, names))
    return Result(plan, res.status.name.lower(), seconds, res.status is S.SOLVED_OPTIMALLY)


class TimeCapExceeded(Exception):
    """Raised by :func:`time_cap` when its time is up."""


@contextmanager
def time_cap(seconds: float) -> Iterator[None]:
    """Raise :class:`TimeCapExceeded` in this (main) thread after ``seconds``."""

    def fire(_sig: int, _frame: object) -> None:
        raise TimeCapExceeded

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def solve_pyperplan(problem: PlacementProblem, time_limit_s: float = 60.0) -> Result:
    """pyperplan's A* with LM-cut on the cost-free encoding (fewest actions)."""
    from pyperplan.heuristics.lm_cut import LmCutHeuristic
    from pyperplan.planner import _ground, _parse, _search
    from pyperplan.search import astar_search

    task = to_pddl(problem, costs=False)
    began = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        d, p = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        d.write_text(task.domain)
        p.write_text(task.problem)
        try:
            with time_cap(time_limit_s):
                grounded = _ground(_parse(str(d), str(p)))
                ops = _search(grounded, astar_search, LmCutHeuristic(grounded))
        except TimeCapExceeded:
            return Result(None, "timeout", time.perf_counter() - began)
    seconds = time.perf_counter() - began
    if ops is None:
        return Result(None, "unsolvable", seconds)
    plan = placed_plan(problem, moves_from_actions(task, [op.name for op in ops]))
    return Result(plan, "solved", seconds, True)
