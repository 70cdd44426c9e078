"""The simulated KeJia: scene specs, the object catalogue, textures, scene generation.

``load_scene("table1")`` gives the paper's scene, ``random_scene(seed, n)`` a random one;
``docs/scene-spec.md`` documents the scene file format.

The renderer and the ``sim`` source (registered on import) build on the scene model
exported here.
"""

from recorder.sim.generate import GeneratorParams, random_scene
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
    "GeneratorParams",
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
    "random_scene",
]
from recorder.sim import source as _source  # noqa: F401  (registers the "sim" source)
