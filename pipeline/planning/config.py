"""How a planner searches, and the limits every planner honours.

:class:`PlannerConfig` is the one typed configuration of the planners of the registry
(:mod:`.planners`): the ASP planner reads all of it, the breadth-first reference the
limits (``max_horizon``, ``time_limit_s``, ``memory_limit_mb``). Limits are validated when
the configuration is made: finite positive numbers up to a documented maximum
(``inf``, ``nan``, ``0``, ``-1``, ``True`` are errors naming the field, the value and the
bounds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pipeline.planning.errors import PlanningError

__all__ = [
    "DEFAULT_MEMORY_LIMIT_MB",
    "MAX_HORIZON",
    "MAX_MEMORY_LIMIT_MB",
    "MAX_THREADS",
    "MAX_TIME_LIMIT_S",
    "PlannerConfig",
    "check_memory_limit",
    "check_time_limit",
]

MAX_TIME_LIMIT_S = 86_400.0          # one day
DEFAULT_MEMORY_LIMIT_MB = 2048.0     # MiB
MAX_MEMORY_LIMIT_MB = 1_048_576.0    # 1 TiB
MAX_HORIZON = 100_000                # steps
MAX_THREADS = 64


def check_time_limit(value: Any) -> float:
    """``value`` as a time limit in seconds: a finite number in (0, :data:`MAX_TIME_LIMIT_S`]."""
    return _positive(value, MAX_TIME_LIMIT_S, "seconds")


def check_memory_limit(value: Any) -> float:
    """``value`` as a memory limit in MiB: a finite number in (0, :data:`MAX_MEMORY_LIMIT_MB`]."""
    return _positive(value, MAX_MEMORY_LIMIT_MB, "MiB")


def _positive(value: Any, maximum: float, unit: str) -> float:
    ok = (isinstance(value, int | float) and not isinstance(value, bool)
          and math.isfinite(value) and 0 < value <= maximum)
    if not ok:
        raise PlanningError(f"must be a finite number of {unit} in (0, {maximum:.15g}], "
                            f"not {value!r}")
    return float(value)


def _count(value: Any, low: int, high: int, what: str) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise PlanningError(f"must be {what} from {low} to {high}, not {value!r}")


@dataclass(frozen=True, slots=True)
class PlannerConfig:
    """How the planners search and what bounds them.

    ``max_horizon`` caps the plan length (default: ``2 * movable`` (+1 to give), enough for
    any solvable scene because no optimal plan grasps an object other than the target
    twice; at most :data:`MAX_HORIZON`). ``time_limit_s`` bounds the whole of one
    ``plan`` call, grounding and search (``None``: no limit; the horizon cap and the memory
    limit bound the work anyway; at most :data:`MAX_TIME_LIMIT_S`). ``memory_limit_mb``
    bounds the planner's main data (MiB, default :data:`DEFAULT_MEMORY_LIMIT_MB`): the ASP
    planner's estimated ground program before it is grounded, the breadth-first search's
    estimated stored states (``docs/planning.md`` says how each is estimated).

    ASP only: ``prune`` restricts the movable objects to the target and its transitive
    blockers; ``use_lower_bound`` starts solving at the blockers' lower bound instead of
    horizon 0 and grounds no grasp of an object before its own blockers' bound;
    ``detect_cycles`` reports a blocking cycle before solving (without it the solver
    proves every horizon up to the cap unsatisfiable). ``search_control`` loads
    ``search.lp`` (dominance constraint and tie-break heuristic); with it,
    ``break_symmetry`` delays the earliest grasp of interchangeable objects so that each
    class is taken in increasing id order (the tie-break's order anyway). ``threads`` is
    clingo's ``--parallel-mode`` (1 keeps plans deterministic).
    """

    max_horizon: int | None = None
    prune: bool = True
    use_lower_bound: bool = True
    detect_cycles: bool = True
    search_control: bool = True
    break_symmetry: bool = True
    time_limit_s: float | None = None
    memory_limit_mb: float = DEFAULT_MEMORY_LIMIT_MB
    threads: int = 1

    def __post_init__(self) -> None:
        try:
            if self.max_horizon is not None:
                _count(self.max_horizon, 0, MAX_HORIZON, "a number of steps")
        except PlanningError as err:
            raise PlanningError(f"max_horizon {err}") from None
        for name, check in (("time_limit_s", check_time_limit),
                            ("memory_limit_mb", check_memory_limit)):
            value = getattr(self, name)
            if value is None and name == "time_limit_s":
                continue
            try:
                check(value)
            except PlanningError as err:
                raise PlanningError(f"{name} {err}") from None
        try:
            _count(self.threads, 1, MAX_THREADS, "a number of threads")
        except PlanningError as err:
            raise PlanningError(f"threads {err}") from None
        for name in ("prune", "use_lower_bound", "detect_cycles", "search_control",
                     "break_symmetry"):
            if not isinstance(getattr(self, name), bool):
                raise PlanningError(f"{name} must be true or false, not "
                                    f"{getattr(self, name)!r}")
