"""The sim package's room (DESIGN.md): what it may import, and its public surface."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import sim

SIM = Path(sim.__file__).resolve().parent
THIRD_PARTY = {"numpy", "open3d", "cv2", "yaml"}
"""numpy, open3d and OpenCV (DESIGN.md), PyYAML for the scene files."""
RECORDER = {"recorder.samples", "recorder.topics", "recorder.errors"}
"""The log format's sample types and topic names, and the Source protocol's SourceError."""


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
    return out


def test_sim_imports_only_what_its_room_allows() -> None:
    bad = {}
    for path in sorted(SIM.rglob("*.py")):
        for name in _imports(path):
            top = name.split(".")[0]
            if top in sys.stdlib_module_names or top in THIRD_PARTY or top == "sim":
                continue
            if top == "recorder" and name in RECORDER:
                continue
            bad.setdefault(path.name, []).append(name)
    assert not bad, f"imports outside the sim room: {bad}"


def test_the_public_surface_holds_the_verbs_and_records() -> None:
    for name in sim.__all__:
        assert getattr(sim, name) is not None, name
    for verb in ("load_scene", "random_scene", "open_sim_source", "execute_plan",
                 "builtin_scene_names"):
        assert callable(getattr(sim, verb)), verb
    scene = sim.load_scene("table1")
    assert isinstance(scene, sim.SceneSpec)
    assert sim.SceneSpec.loads(scene.dumps("json")) == scene
    assert sim.SceneSpec.from_json_dict(scene.to_json_dict()) == scene
    assert issubclass(sim.SceneError, sim.SimError)
    assert issubclass(sim.ExecutionError, sim.SimError)
