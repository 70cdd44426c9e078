"""Writing the file form of a scene (``docs/scene-spec.md``): plain data and text.

:func:`to_json_dict` is the complete, explicit form (catalogue references expanded),
:func:`dumps` its YAML or JSON text, complete or compact (defaults left out, catalogue
objects by name: the form to write by hand). :mod:`sim.scenefile` reads both back; the
:class:`~sim.scene.SceneSpec` methods of the same names are the usual way in.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sim.errors import SceneError
from sim.objects import CATALOGUE, ObjectModel
from sim.poses import Pose
from sim.rig import CameraSpec, NoiseSpec
from sim.scene import SceneSpec, Speaker
from sim.scenefile import SCENE_FORMAT

__all__ = ["dumps", "to_json_dict"]


def _pose_dict(p: Pose) -> dict[str, Any]:
    return {"position": list(p.position), "rotation": list(p.rotation)}


def _camera_dict(c: CameraSpec) -> dict[str, Any]:
    out: dict[str, Any] = {"frame_id": c.frame_id, "width": c.width, "height": c.height,
                           "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy,
                           "distortion": list(c.distortion), "rate_hz": c.rate_hz,
                           **_pose_dict(c.pose)}
    if c.depth_range is not None:
        out["depth_range"] = list(c.depth_range)
    return out


def to_json_dict(scene: SceneSpec) -> dict[str, Any]:
    """The complete, explicit file form of ``scene`` (catalogue references expanded)."""
    t, r, s, li = scene.table, scene.room, scene.sensors, scene.lighting
    return {
        "format": SCENE_FORMAT,
        "name": scene.name,
        "description": scene.description,
        "seed": scene.seed,
        "start_ns": scene.start_ns,
        "table": {"center": list(t.center), "size": list(t.size), "height": t.height,
                  "thickness": t.thickness, "leg_size": t.leg_size, "leg_inset": t.leg_inset,
                  "color": list(t.color)},
        "room": {"center": list(r.center), "size": list(r.size), "height": r.height,
                 "wall_thickness": r.wall_thickness, "wall_color": list(r.wall_color),
                 "floor_color": list(r.floor_color)},
        "sensors": {
            "kinect": _camera_dict(s.kinect),
            "camera_1394": _camera_dict(s.camera_1394),
            "laser": {"frame_id": s.laser.frame_id, **_pose_dict(s.laser.pose),
                      "fov_deg": s.laser.fov_deg, "beams": s.laser.beams,
                      "rate_hz": s.laser.rate_hz, "range_min": s.laser.range_min,
                      "range_max": s.laser.range_max},
            "tf_rate_hz": s.tf_rate_hz,
        },
        "lighting": {"direction": list(li.direction), "ambient": li.ambient,
                     "intensity": li.intensity},
        "noise": {k: getattr(scene.noise, k) for k in NoiseSpec.__dataclass_fields__},
        "objects": [
            {"id": o.id, "name": o.name, "categories": list(o.categories),
             "shape": o.shape.value, "size": list(o.size), "position": list(o.position),
             "yaw": o.yaw, "on": o.on, "colors": [list(c) for c in o.colors],
             "texture_seed": o.texture_seed, "dark": o.dark, "specular": o.specular}
            for o in scene.objects],
        "dialogue": [{"time_s": d.time_s, "speaker": Speaker(d.speaker).value, "text": d.text,
                      "confidence": d.confidence} for d in scene.dialogue],
    }


def _compact(scene: SceneSpec, full: dict[str, Any],
             catalogue: Mapping[str, ObjectModel]) -> dict[str, Any]:
    """``full`` without what the loader fills in: default values and catalogue fields."""
    default = to_json_dict(SceneSpec("default", ()))
    out: dict[str, Any] = {"format": full["format"], "name": full["name"]}
    if full["description"]:
        out["description"] = full["description"]
    out["seed"], out["start_ns"] = full["seed"], full["start_ns"]

    def diff(have: dict[str, Any], base: dict[str, Any], pose: bool = False) -> dict[str, Any]:
        d = {k: v for k, v in have.items() if base.get(k) != v}
        if pose and ({"position", "rotation"} & d.keys()):  # a pose is written whole
            d["position"], d["rotation"] = have["position"], have["rotation"]
        return d

    for key in ("table", "room", "lighting", "noise"):
        d = diff(full[key], default[key])
        if d:
            out[key] = d
    sensors = {}
    for key in ("kinect", "camera_1394", "laser"):
        d = diff(full["sensors"][key], default["sensors"][key], pose=True)
        if d:
            sensors[key] = d
    if full["sensors"]["tf_rate_hz"] != default["sensors"]["tf_rate_hz"]:
        sensors["tf_rate_hz"] = full["sensors"]["tf_rate_hz"]
    if sensors:
        out["sensors"] = sensors
    objects = []
    for o, entry in zip(scene.objects, full["objects"], strict=True):
        model = catalogue.get(o.name)
        if model is None:
            objects.append(entry)
            continue
        ref = {"name": model.name, "categories": list(model.categories),
               "shape": model.shape.value, "size": list(model.size), "yaw": 0.0, "on": None,
               "colors": [list(c) for c in model.colors], "texture_seed": 0,
               "dark": model.dark, "specular": model.specular}
        short = {"id": o.id, "object": model.name, "position": entry["position"]}
        short.update({k: v for k, v in entry.items()
                      if k not in ("id", "name", "position") and ref.get(k) != v})
        objects.append(short)
    out["objects"] = objects
    out["dialogue"] = [{k: v for k, v in d.items() if k != "confidence" or v != 1.0}
                       for d in full["dialogue"]]
    return out


def dumps(scene: SceneSpec, fmt: str = "yaml", *, compact: bool = False,
          catalogue: Mapping[str, ObjectModel] | None = None) -> str:
    """The scene's file form as YAML (default) or JSON text; :func:`loads` reads both
    back to an equal :class:`SceneSpec`.

    ``compact`` leaves out default values and refers to catalogue objects by name
    (``object: porridge``), the form to write by hand; otherwise every field is explicit.
    """
    data = to_json_dict(scene)
    if compact:
        data = _compact(scene, data, CATALOGUE if catalogue is None else catalogue)
    if fmt == "json":
        import json

        return json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    if fmt != "yaml":
        raise SceneError(f"unknown scene text format {fmt!r} (expected 'yaml' or 'json')")
    import yaml

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return str(yaml.dump(data, Dumper=dumper, sort_keys=False, allow_unicode=True, width=100,
                         default_flow_style=None))
