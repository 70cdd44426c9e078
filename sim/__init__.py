"""The simulated KeJia: scene specs, the object catalogue, textures, scene generation.

``load_scene("table1")`` gives the paper's scene, ``random_scene(seed, n)`` a random one;
``docs/scene-spec.md`` documents the scene file format.

The renderer and the ``sim`` source (``recorder.sources`` opens it by name) build on the
scene model exported here. The recorder sees this package only through the source registry.
"""

from sim.generate import GeneratorParams, random_scene
from sim.objects import CATALOGUE, PAPER_OBJECTS, ObjectModel, Shape, find_model
from sim.scene import (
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
