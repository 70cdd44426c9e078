"""The planning errors: one root (:class:`PlanningError`) and one subclass per reason.

Every "no plan" outcome is one of these, with a message that names the objects involved
and what would fix the input.
"""

from __future__ import annotations

from pipeline.errors import PipelineError

__all__ = [
    "BlockingCycleError",
    "GoalUnreachableError",
    "HorizonLimitError",
    "InvalidPlanError",
    "MemoryLimitError",
    "NoFreeSpaceError",
    "PlacementError",
    "PlanningError",
    "PlanningTimeoutError",
    "SearchLimitError",
    "TargetResolutionError",
    "UnknownTargetError",
    "UnreachableError",
]


class PlanningError(PipelineError):
    """Root of every error of :mod:`pipeline.planning`."""


class UnknownTargetError(PlanningError):
    """The target is not an object of the knowledge base."""

    def __init__(self, target: int, known: tuple[int, ...]) -> None:
        self.target = target
        self.known = known
        shown = ", ".join(map(str, known[:20])) + (", ..." if len(known) > 20 else "")
        super().__init__(
            f"target {target} is not an object of the knowledge base (objects: {shown or 'none'})")


class BlockingCycleError(PlanningError):
    """Objects that block the target block each other in a cycle: no grasp order exists.

    ``cycle`` lists the objects ``c0, c1, ..., ck`` with ``c(i+1)`` blocking ``c(i)`` and
    ``ck`` blocking ``c0``; ``reasons`` holds one sentence per edge.
    """

    def __init__(self, target: int, cycle: tuple[int, ...], reasons: tuple[str, ...]) -> None:
        self.target = target
        self.cycle = cycle
        self.reasons = reasons
        path = " <- ".join(map(str, (*cycle, cycle[0])))
        super().__init__(
            f"no plan for {target}: its blockers form a cycle {path} ({'; '.join(reasons)}); "
            "every object of the cycle waits for another to be removed first (check the "
            "perceived front/behind and above/below relations)")


class HorizonLimitError(PlanningError):
    """No plan exists within the allowed number of steps."""

    def __init__(self, target: int, max_horizon: int, lower_bound: int | None = None) -> None:
        self.target = target
        self.max_horizon = max_horizon
        self.lower_bound = lower_bound
        if lower_bound is not None and lower_bound > max_horizon:
            why = (f"getting {target} needs at least {lower_bound} steps, more than the "
                   f"horizon limit of {max_horizon}; raise the limit (--max-horizon)")
        else:
            why = (f"no plan for {target} within the horizon limit of {max_horizon} steps; "
                   "raise the limit (--max-horizon)")
        super().__init__(why)


class PlanningTimeoutError(PlanningError):
    """The planner did not finish within the time limit (grounding or search)."""

    def __init__(self, target: int, time_limit_s: float, horizon: int,
                 stage: str = "solving") -> None:
        self.target = target
        self.time_limit_s = time_limit_s
        self.horizon = horizon
        self.stage = stage
        super().__init__(
            f"no plan for {target} within the time limit of {time_limit_s:g} s "
            f"({stage} stopped at horizon {horizon}); raise the limit (--time-limit)")


class MemoryLimitError(PlanningError):
    """The planner's data would exceed the memory limit (ground program, stored states)."""

    def __init__(self, target: int, memory_limit_mb: float, needed_mb: float,
                 what: str) -> None:
        self.target = target
        self.memory_limit_mb = memory_limit_mb
        self.needed_mb = needed_mb
        super().__init__(
            f"no plan for {target} within the memory limit of {memory_limit_mb:g} MiB: "
            f"{what} would take about {needed_mb:.0f} MiB; raise the limit (--memory-limit) "
            "or plan on fewer objects")


class GoalUnreachableError(PlanningError):
    """An exhaustive search proved that no sequence of actions reaches the goal."""


class SearchLimitError(PlanningError):
    """The reference breadth-first search exceeded its state budget (scene too large)."""


class TargetResolutionError(PlanningError):
    """A target description (a sentence) does not denote exactly one object."""

    def __init__(self, message: str, candidates: tuple[int, ...] = ()) -> None:
        self.candidates = candidates
        super().__init__(message)


class InvalidPlanError(PlanningError):
    """A plan violates a precondition or does not reach its goal (see :mod:`.validate`)."""


class PlacementError(PlanningError):
    """A placement problem cannot be set up or solved (see ``docs/planning.md``)."""


class NoFreeSpaceError(PlacementError):
    """An object that must be moved has nowhere to go on the table."""


class UnreachableError(PlacementError):
    """A target, or an object that must be moved, is outside the arm's reach."""
