"""Plan execution in the simulator: grasps, put-downs and hand-overs applied to a scene.

The simulated robot executes a plan given as plain ``(action, object_id)`` pairs (the
recorder does not know the planner's types; ``Plan.actions`` gives exactly this form):

- ``grasp``: the object leaves the table and moves with the gripper (lifted ``lift``
  metres above where it stood, :attr:`SimState.held_position`). The gripper needs an empty
  hand and nothing standing on the object;
- ``putdown``: the held object is set down on the table top in free space, clear of
  every other object: in a staging area at the side of the table, beyond the lateral
  extent of everything on it, so that it is neither in front of, behind, on nor under
  any object. Slots fill outwards on the left side (larger y) and then the right side;
  when both are full, the first collision-free spot of a fixed grid scan is used. The
  choice depends only on the scene, so execution is deterministic;
- ``give``: the held object is handed over to the user and leaves the scene.

Every intermediate scene is a valid :class:`SceneSpec` (no overlaps, nothing off the
table), so it can be rendered, recorded and perceived again: re-deriving the spatial
relations from the scene after the clearing steps shows the target freed.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

from sim.errors import ExecutionError, SceneError
from sim.scene import SceneSpec
from sim.world import ObjectSpec, footprints_overlap

__all__ = [
    "ExecutedStep",
    "Execution",
    "ExecutionError",
    "SimState",
    "StagingConfig",
    "apply_step",
    "execute_plan",
]

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]

ACTIONS = ("grasp", "putdown", "give")



@dataclass(frozen=True, slots=True)
class StagingConfig:
    """Where put-down objects go: ``gap`` metres of clearance to every other object's
    lateral extent, ``edge_margin`` from the table's edges, ``grid`` the step of the
    fallback scan; a held object is lifted ``lift`` metres."""

    gap: float = 0.03
    edge_margin: float = 0.01
    grid: float = 0.01
    lift: float = 0.15

    def __post_init__(self) -> None:
        if self.gap < 0 or self.edge_margin < 0 or self.grid <= 0 or self.lift < 0:
            raise ExecutionError("staging: gap, edge_margin and lift must be >= 0, grid > 0")


@dataclass(frozen=True, slots=True)
class SimState:
    """The simulated world between two steps: the objects on the table (``scene``), the
    one in the gripper, and the ones handed over, in order."""

    scene: SceneSpec
    held: ObjectSpec | None = None
    held_position: Vec3 | None = None
    given: tuple[ObjectSpec, ...] = ()

    @property
    def on_table(self) -> tuple[int, ...]:
        return self.scene.ids


@dataclass(frozen=True, slots=True)
class ExecutedStep:
    """One executed action: where the object was before and is after (``None``: in the
    gripper before a put-down / after a grasp, or with the user after a hand-over)."""

    step: int
    action: str
    object_id: int
    before: Vec3 | None
    after: Vec3 | None


@dataclass(frozen=True, slots=True)
class Execution:
    """Every state (the initial one, then one after each step) and the executed steps."""

    states: tuple[SimState, ...]
    steps: tuple[ExecutedStep, ...]

    @property
    def final(self) -> SimState:
        return self.states[-1]


def execute_plan(scene: SceneSpec, plan: Iterable[tuple[str, int]],
                 config: StagingConfig | None = None) -> Execution:
    """Execute ``plan`` (``(action, object_id)`` pairs) on ``scene``.

    Raises :class:`ExecutionError` at the first step that cannot be executed.
    """
    cfg = config or StagingConfig()
    state = SimState(scene)
    states = [state]
    done: list[ExecutedStep] = []
    for i, (action, object_id) in enumerate(plan):
        state, executed = apply_step(state, str(action), int(object_id), i, cfg)
        states.append(state)
        done.append(executed)
    return Execution(tuple(states), tuple(done))


def apply_step(state: SimState, action: str, object_id: int, step: int = 0,
               config: StagingConfig | None = None) -> tuple[SimState, ExecutedStep]:
    """The state after ``action(object_id)``, and the record of what moved."""
    cfg = config or StagingConfig()
    where = f"step {step} {action}({object_id},{step})"
    if action not in ACTIONS:
        raise ExecutionError(f"{where}: unknown action {action!r} (expected one of {ACTIONS})")
    scene = state.scene
    if action == "grasp":
        if state.held is not None:
            raise ExecutionError(f"{where}: the gripper already holds {state.held.id}")
        if object_id not in scene.ids:
            raise ExecutionError(f"{where}: object {object_id} is not on the table "
                                 f"(on the table: {list(scene.ids)})")
        on_top = sorted(o.id for o in scene.objects if o.on == object_id)
        if on_top:
            raise ExecutionError(f"{where}: {on_top} stand(s) on {object_id}; "
                                 "grasping it would knock them over")
        resolved = {r.id: r for r in scene.resolved_objects()}[object_id]
        x, y, z = resolved.position
        rest = [o for o in scene.objects if o.id != object_id]
        held = scene.object(object_id)
        new = SimState(_with(scene, rest, where), held, (x, y, z + cfg.lift), state.given)
        return new, ExecutedStep(step, action, object_id, resolved.position, None)
    if state.held is None or state.held.id != object_id:
        holding = "nothing" if state.held is None else str(state.held.id)
        raise ExecutionError(f"{where}: the gripper holds {holding}, not {object_id}")
    if action == "give":
        new = SimState(scene, None, None, (*state.given, state.held))
        return new, ExecutedStep(step, action, object_id, None, None)
    placed = replace(state.held, position=_free_spot(scene, state.held, cfg, where), on=None)
    new_scene = _with(scene, [*scene.objects, placed], where)
    after = {r.id: r for r in new_scene.resolved_objects()}[object_id].position
    return (SimState(new_scene, None, None, state.given),
            ExecutedStep(step, action, object_id, None, after))


def _with(scene: SceneSpec, objects: list[ObjectSpec], where: str) -> SceneSpec:
    try:
        return scene.with_objects(objects)
    except SceneError as err:
        raise ExecutionError(f"{where}: the resulting scene is not valid: {err}") from err


def _free_spot(scene: SceneSpec, obj: ObjectSpec, cfg: StagingConfig, where: str) -> Vec2:
    """A table position for ``obj`` whose lateral extent is clear of every object."""
    (x0, x1), (y0, y1) = scene.table.x_range, scene.table.y_range
    ex, ey = obj.footprint_extent()
    x = (x0 + x1) / 2
    if scene.objects:
        lo = min(o.position[1] - o.footprint_extent()[1] / 2 for o in scene.objects)
        hi = max(o.position[1] + o.footprint_extent()[1] / 2 for o in scene.objects)
        left = hi + cfg.gap + ey / 2
        if left + ey / 2 <= y1 - cfg.edge_margin:
            return (x, left)
        right = lo - cfg.gap - ey / 2
        if right - ey / 2 >= y0 + cfg.edge_margin:
            return (x, right)
    else:
        return ((x0 + x1) / 2, (y0 + y1) / 2)
    # Both sides are full: the first spot (front to back, left to right) that collides
    # with nothing, keeping the edge margin.
    nx = int((x1 - x0 - ex - 2 * cfg.edge_margin) / cfg.grid)
    ny = int((y1 - y0 - ey - 2 * cfg.edge_margin) / cfg.grid)
    for i in range(nx + 1):
        px = x0 + cfg.edge_margin + ex / 2 + i * cfg.grid
        for j in range(ny + 1):
            py = y1 - cfg.edge_margin - ey / 2 - j * cfg.grid
            cand = replace(obj, position=(px, py), on=None)
            if not any(footprints_overlap(cand, o) for o in scene.objects):
                return (px, py)
    raise ExecutionError(f"{where}: there is no free spot on the table for {obj.id} "
                         f"({obj.name!r})")
