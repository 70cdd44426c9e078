"""The simulated KeJia's world as a typed value: a :class:`SceneSpec`.

A :class:`SceneSpec` is everything the simulator needs to produce a recording: the table
and the room the laser sees, the objects on the table (:class:`~sim.world.ObjectSpec`,
possibly stacked), the sensor rig (:class:`~sim.rig.SensorRig`: Kinect, 1394 camera,
laser), the lighting, the sensor noise parameters (:class:`~sim.rig.NoiseSpec`) and a
timed dialogue script. It is immutable and validated on construction
(:func:`sim.validate.validate_scene`), so a scene that exists is physically consistent (no
overlapping objects, nothing off the table, no stacking cycles); a bad scene raises
:class:`~sim.errors.SceneError` naming the offending field.

:meth:`SceneSpec.resolved_objects` turns the placement (x, y on the table, what an object
stands on) into full poses; the renderer, the ground-truth topic and the spatial-relation
tests all use this one computation.

The file form (YAML or JSON, ``docs/scene-spec.md``) is :mod:`sim.scenefile` (reading)
and :mod:`sim.scenewrite` (writing):
:meth:`SceneSpec.to_json_dict` / :meth:`SceneSpec.from_json_dict` for plain data,
:meth:`SceneSpec.dumps` / :meth:`SceneSpec.loads` for text, :func:`sim.load_scene` for a
built-in name, a file or text.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

from recorder.samples import GroundTruthObject
from sim.errors import SceneError
from sim.limits import MAX_DIALOGUE_TIME_S, MAX_TEXT_CHARS, check_number, check_text
from sim.objects import ObjectModel
from sim.poses import Pose
from sim.rig import NoiseSpec, SensorRig
from sim.validate import validate_scene
from sim.world import LightingSpec, ObjectSpec, ResolvedObject, RoomSpec, TableSpec, resolve_objects

__all__ = ["DEFAULT_START_NS", "DialogueLine", "SceneSpec", "Speaker"]

DEFAULT_START_NS = 1_767_225_600_000_000_000  # 2026-01-01T00:00:00Z, a fixed capture epoch


class Speaker(StrEnum):
    """Who says a line of the dialogue script."""

    USER = "user"
    ROBOT = "robot"


@dataclass(frozen=True, slots=True)
class DialogueLine:
    """One scripted utterance ``time_s`` seconds after the scene's ``start_ns``;
    ``confidence`` is the ASR confidence (1.0 for the robot's own lines)."""

    time_s: float
    speaker: Speaker
    text: str
    confidence: float = 1.0

    def __post_init__(self) -> None:
        check_number(self.time_s, "time_s", 0.0, MAX_DIALOGUE_TIME_S, "s")
        try:
            object.__setattr__(self, "speaker", Speaker(self.speaker))
        except ValueError as err:
            raise SceneError(
                f"speaker must be 'user' or 'robot', got {self.speaker!r}") from err
        check_text(self.text, "text", MAX_TEXT_CHARS)
        if not 0.0 <= self.confidence <= 1.0:
            raise SceneError(f"confidence must be in [0, 1], got {self.confidence!r}")

    def capture_ns(self, start_ns: int) -> int:
        return start_ns + round(self.time_s * 1e9)


@dataclass(frozen=True, slots=True)
class SceneSpec:
    """A complete simulated scene; validated on construction (see the module docstring).

    ``seed`` drives every random choice of the simulator (noise); ``start_ns`` is the
    capture time of the first frame (nanoseconds since the Unix epoch, fixed so that the
    same spec gives the same recording).
    """

    name: str
    objects: tuple[ObjectSpec, ...]
    seed: int = 0
    start_ns: int = DEFAULT_START_NS
    table: TableSpec = field(default_factory=TableSpec)
    room: RoomSpec = field(default_factory=RoomSpec)
    sensors: SensorRig = field(default_factory=SensorRig)
    lighting: LightingSpec = field(default_factory=LightingSpec)
    noise: NoiseSpec = field(default_factory=NoiseSpec)
    dialogue: tuple[DialogueLine, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "dialogue", tuple(self.dialogue))
        validate_scene(self)

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(o.id for o in self.objects)

    def object(self, object_id: int) -> ObjectSpec:
        for o in self.objects:
            if o.id == object_id:
                return o
        raise SceneError(f"scene {self.name!r} has no object with id {object_id}")

    def with_objects(self, objects: Iterable[ObjectSpec]) -> SceneSpec:
        """The same scene with other objects (validated), e.g. after a robot moved one."""
        return replace(self, objects=tuple(objects))

    def with_object(self, obj: ObjectSpec) -> SceneSpec:
        """The scene with ``obj`` replacing the object of the same id (or added last)."""
        if obj.id not in self.ids:
            return self.with_objects((*self.objects, obj))
        return self.with_objects(obj if o.id == obj.id else o for o in self.objects)

    def without_objects(self, ids: Iterable[int]) -> SceneSpec:
        """The scene without the objects ``ids`` (e.g. one in the robot's gripper)."""
        drop = set(ids)
        missing = drop - set(self.ids)
        if missing:
            raise SceneError(f"scene {self.name!r} has no object with id {min(missing)}")
        return self.with_objects(o for o in self.objects if o.id not in drop)

    def resolved_objects(self) -> tuple[ResolvedObject, ...]:
        """Every object's full pose, in the order of :attr:`objects`.

        The z of an object's centre is the table height (or the top of the object it
        stands on) plus half its height; its rotation is its yaw about z.
        """
        return resolve_objects(self.objects, self.table.height)

    def ground_truth_objects(self) -> tuple[GroundTruthObject, ...]:
        """Every object's ground truth (the ``/sim/ground_truth`` records), in order."""
        return tuple(r.to_ground_truth() for r in self.resolved_objects())

    def transforms(self) -> tuple[tuple[str, Pose], ...]:
        """``(child_frame_id, pose in base_link)`` of each sensor."""
        s = self.sensors
        return ((s.kinect.frame_id, s.kinect.pose), (s.camera_1394.frame_id, s.camera_1394.pose),
                (s.laser.frame_id, s.laser.pose))

    # ----------------------------------------------------------------- file form

    def to_json_dict(self) -> dict[str, Any]:
        """The complete, explicit file form (plain data; catalogue references expanded)."""
        from sim.scenewrite import to_json_dict

        return to_json_dict(self)

    @classmethod
    def from_json_dict(cls, data: Mapping[str, Any],
                       catalogue: Mapping[str, ObjectModel] | None = None) -> SceneSpec:
        """A scene from its file form (parsed YAML/JSON); see ``docs/scene-spec.md``."""
        from sim.scenefile import from_json_dict

        return from_json_dict(data, catalogue)

    def dumps(self, fmt: str = "yaml", *, compact: bool = False,
              catalogue: Mapping[str, ObjectModel] | None = None) -> str:
        """The file form as YAML (default) or JSON text, which :meth:`loads` reads back to
        an equal scene; ``compact`` leaves out defaults and refers to catalogue objects by
        name (the form to write by hand)."""
        from sim.scenewrite import dumps

        return dumps(self, fmt, compact=compact, catalogue=catalogue)

    @classmethod
    def loads(cls, text: str, catalogue: Mapping[str, ObjectModel] | None = None
              ) -> SceneSpec:
        """A scene from its YAML or JSON text."""
        from sim.scenefile import loads

        return loads(text, catalogue)
