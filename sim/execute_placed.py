"""Executing a placement plan in the simulator: every put-down at the pose it names.

A placement plan (``pipeline.planning.PlacedPlan.poses``) is given as plain
``(action, object_id, pose, support)`` tuples (the simulator does not import the
planner): ``pose`` is the box centre ``(x, y, z)`` in ``base_link`` the planner expects
(``None`` for a hand-over), ``support`` the id of the object it stands on (``None``: the
table). Grasps and hand-overs are :func:`sim.execute.apply_step`'s; a put-down sets the
held object at ``(x, y)`` on its support, and the step fails with
:class:`~sim.errors.ExecutionError` when

- the pose is outside the arm's reach (:class:`ArmReach`: the planar distance from the
  shoulder), also checked for every grasp;
- the resulting scene is not valid (:class:`~sim.scene.SceneSpec` refuses overlapping
  objects, anything off the table or over the edge of what it stands on);
- the object does not come to rest at the expected height (more than ``tolerance_m``
  from the planned z: a planned support that is not there, or a wrong size).

Re-deriving the spatial relations of the scenes of the run (perception's
``build_kb`` on the ground truth, as the tests do) shows what the plan did.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

from sim.errors import ExecutionError, SceneError
from sim.execute import ExecutedStep, Execution, SimState, apply_step
from sim.scene import SceneSpec

__all__ = ["ArmReach", "PlacedAction", "apply_placed_step", "execute_placed_plan"]

Vec3 = tuple[float, float, float]
PlacedAction = tuple[str, int, Vec3 | None, int | None]


@dataclass(frozen=True, slots=True)
class ArmReach:
    """The arm's workspace: planar distance from ``shoulder_xy`` between ``min_m`` and
    ``max_m`` (metres; defaults as the planner's ``Workspace``); ``tolerance_m`` is how far
    a put-down may come to rest from the planned height."""

    shoulder_xy: tuple[float, float] = (0.0, 0.0)
    min_m: float = 0.30
    max_m: float = 1.00
    tolerance_m: float = 0.002

    def __post_init__(self) -> None:
        if not 0 <= self.min_m < self.max_m or self.tolerance_m < 0:
            raise ExecutionError("arm reach: need 0 <= min_m < max_m and tolerance_m >= 0")

    def check(self, where: str, what: str, xy: tuple[float, float]) -> None:
        d = math.hypot(xy[0] - self.shoulder_xy[0], xy[1] - self.shoulder_xy[1])
        if not self.min_m <= d <= self.max_m:
            raise ExecutionError(f"{where}: {what} at ({xy[0]:.3f}, {xy[1]:.3f}) is {d:.3f} m "
                                 f"from the shoulder, outside the arm's reach of "
                                 f"{self.min_m:g} to {self.max_m:g} m")


def execute_placed_plan(scene: SceneSpec, plan: Iterable[PlacedAction],
                        reach: ArmReach | None = None) -> Execution:
    """Execute ``plan`` on ``scene``; raises :class:`ExecutionError` at the first step
    that cannot be executed."""
    arm = reach or ArmReach()
    state = SimState(scene)
    states = [state]
    done: list[ExecutedStep] = []
    for i, (action, object_id, pose, support) in enumerate(plan):
        state, executed = apply_placed_step(state, str(action), int(object_id), pose,
                                            support, i, arm)
        states.append(state)
        done.append(executed)
    return Execution(tuple(states), tuple(done))


def apply_placed_step(state: SimState, action: str, object_id: int, pose: Vec3 | None,
                      support: int | None, step: int = 0,
                      reach: ArmReach | None = None) -> tuple[SimState, ExecutedStep]:
    """The state after one step of a placement plan."""
    arm = reach or ArmReach()
    where = f"step {step} {action}({object_id},{step})"
    if action == "grasp" and object_id in state.scene.ids:
        resolved = {r.id: r for r in state.scene.resolved_objects()}[object_id]
        arm.check(where, f"object {object_id}", resolved.position[:2])
    if action != "putdown":
        return apply_step(state, action, object_id, step)
    if state.held is None or state.held.id != object_id:
        holding = "nothing" if state.held is None else str(state.held.id)
        raise ExecutionError(f"{where}: the gripper holds {holding}, not {object_id}")
    if pose is None:
        raise ExecutionError(f"{where}: a put-down needs a pose")
    arm.check(where, "the put-down pose", pose[:2])
    placed = replace(state.held, position=(pose[0], pose[1]), on=support)
    try:
        scene = state.scene.with_objects([*state.scene.objects, placed])
    except SceneError as err:
        raise ExecutionError(f"{where}: the resulting scene is not valid: {err}") from err
    after = {r.id: r for r in scene.resolved_objects()}[object_id].position
    if abs(after[2] - pose[2]) > arm.tolerance_m:
        raise ExecutionError(f"{where}: {object_id} comes to rest at z = {after[2]:.3f} m, "
                             f"not the planned {pose[2]:.3f} m")
    return (SimState(scene, None, None, state.given),
            ExecutedStep(step, action, object_id, None, after))
