"""The simulated KeJia: its world (scenes, objects, sensors), renderer, noise, plan execution.

``load_scene("table1")`` gives the paper's scene, ``random_scene(seed, n)`` a random one,
``scene.dumps()`` / ``SceneSpec.loads(text)`` its file form (``docs/scene-spec.md``);
``open_sim_source(scene)`` is the recording source (``recorder.sources`` opens it by name,
the recorder sees this package only through that registry), ``execute_plan`` carries a
plan out in a scene, and ``scene.ground_truth_objects()`` is the ground truth replay and
annotate build reference KBs from. Every error is a :class:`SimError`.
"""

from sim.errors import ExecutionError, SceneError, SimError
from sim.execute import Execution, SimState, StagingConfig, execute_plan
from sim.generate import GeneratorParams, random_scene
from sim.objects import CATALOGUE, PAPER_OBJECTS, ObjectModel, Shape, find_model
from sim.poses import Pose, quaternion_matrix
from sim.primitives import Light, Lighting, Material, Primitive
from sim.render import Renderer
from sim.rig import CameraSpec, LaserSpec, NoiseSpec, SensorRig
from sim.scene import DialogueLine, SceneSpec, Speaker
from sim.scenefile import builtin_scene_names, load_scene
from sim.source import SimSource, open_sim_source
from sim.stage import object_primitives, room_primitives, scene_primitives
from sim.world import LightingSpec, ObjectSpec, ResolvedObject, RoomSpec, TableSpec

__all__ = [
    "CATALOGUE",
    "PAPER_OBJECTS",
    "CameraSpec",
    "DialogueLine",
    "Execution",
    "ExecutionError",
    "GeneratorParams",
    "LaserSpec",
    "Light",
    "Lighting",
    "LightingSpec",
    "Material",
    "NoiseSpec",
    "ObjectModel",
    "ObjectSpec",
    "Pose",
    "Primitive",
    "Renderer",
    "ResolvedObject",
    "RoomSpec",
    "SceneError",
    "SceneSpec",
    "SensorRig",
    "Shape",
    "SimError",
    "SimSource",
    "SimState",
    "Speaker",
    "StagingConfig",
    "TableSpec",
    "builtin_scene_names",
    "execute_plan",
    "find_model",
    "load_scene",
    "object_primitives",
    "open_sim_source",
    "quaternion_matrix",
    "random_scene",
    "room_primitives",
    "scene_primitives",
]
