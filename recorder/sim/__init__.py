"""The simulated KeJia: scene specs, the object catalogue, textures, scene generation.

The renderer and the ``sim`` source (registered on import) build on the scene model
exported here.
"""

from recorder.sim.objects import CATALOGUE, PAPER_OBJECTS, ObjectModel, Shape, find_model
from recorder.sim.scene import (
    CameraSpec,
    DialogueLine,
    LaserSpec,
    LightingSpec,
    NoiseSpec,
    ObjectSpec,
    Pose,
    ResolvedObject,
    RoomSpec,
    SceneError,
    SceneSpec,
    SensorRig,
    Speaker,
    TableSpec,
    builtin_scene_names,
    dump_scene,
    load_scene,
)

__all__ = [
    "CATALOGUE",
    "PAPER_OBJECTS",
    "CameraSpec",
    "DialogueLine",
    "LaserSpec",
    "LightingSpec",
    "NoiseSpec",
    "ObjectModel",
    "ObjectSpec",
    "Pose",
    "ResolvedObject",
    "RoomSpec",
    "SceneError",
    "SceneSpec",
    "SensorRig",
    "Shape",
    "Speaker",
    "TableSpec",
    "builtin_scene_names",
    "dump_scene",
    "find_model",
    "load_scene",
]
from recorder.sim import source as _source  # noqa: F401  (registers the "sim" source)
