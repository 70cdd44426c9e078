"""Reading the file form of a scene (YAML or JSON, ``docs/scene-spec.md``).

:func:`from_json_dict` reads parsed YAML/JSON strictly (typed getters, an error naming
the path of every bad or unknown key, the size limits of :mod:`sim.limits`) into a
:class:`~sim.scene.SceneSpec`; :func:`loads` reads text, :func:`load_scene` a built-in
name, a file or text. :mod:`sim.scenewrite` writes the form back. The
:class:`~sim.scene.SceneSpec` methods of the same names are the usual way in.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sim.errors import SceneError
from sim.limits import (
    MAX_CATEGORIES,
    MAX_COLORS,
    MAX_DIALOGUE_LINES,
    MAX_OBJECTS,
    MAX_SCENE_FILE_BYTES,
    check_color,
    check_count,
)
from sim.objects import CATALOGUE, RGB, ObjectModel, Shape, find_model
from sim.poses import Pose, Vec2, Vec3
from sim.rig import CameraSpec, LaserSpec, NoiseSpec, SensorRig
from sim.scene import DEFAULT_START_NS, DialogueLine, SceneSpec
from sim.world import LightingSpec, ObjectSpec, RoomSpec, TableSpec

__all__ = [
    "SCENES_DIR",
    "SCENE_FORMAT",
    "builtin_scene_names",
    "from_json_dict",
    "load_scene",
    "loads",
]

SCENE_FORMAT = "kejia.scene/1"
SCENES_DIR = Path(__file__).resolve().parent / "scenes"


class _Fields:
    """Strict reading of one mapping: typed getters and an error for unknown keys."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, Mapping):
            raise SceneError(f"{where} must be a mapping, got {type(data).__name__}")
        self.data = dict(data)
        self.where = where
        self.used: set[str] = set()

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = None) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def _path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def num(self, key: str, default: float | None = None) -> float:
        v = self.raw(key, default)
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise SceneError(f"{self._path(key)} must be a number, got {v!r}")
        return _float(v, self._path(key))

    def int_(self, key: str, default: int | None = None) -> int:
        v = self.raw(key, default)
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if isinstance(v, bool) or not isinstance(v, int):
            raise SceneError(f"{self._path(key)} must be an integer, got {v!r}")
        return v

    def bool_(self, key: str, default: bool) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise SceneError(f"{self._path(key)} must be true or false, got {v!r}")
        return v

    def str_(self, key: str, default: str | None = None) -> str:
        v = self.raw(key, default)
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if not isinstance(v, str):
            raise SceneError(f"{self._path(key)} must be a string, got {v!r}")
        return v

    def vec(self, key: str, n: int, default: Iterable[float] | None = None) -> tuple[float, ...]:
        v = self.raw(key, None if default is None else list(default))
        if v is None:
            raise SceneError(f"{self._path(key)} is required")
        if not isinstance(v, list | tuple) or len(v) != n or any(
                isinstance(e, bool) or not isinstance(e, int | float) for e in v):
            raise SceneError(f"{self._path(key)} must be a list of {n} numbers, got {v!r}")
        return tuple(_float(e, self._path(key)) for e in v)

    def color(self, key: str, default: RGB) -> RGB:
        return check_color(self.raw(key, list(default)), self._path(key))

    def sub(self, key: str) -> _Fields:
        v = self.raw(key)
        return _Fields({} if v is None else v, self._path(key))

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used, key=repr)  # YAML keys need not be str
        if unknown:
            raise SceneError(
                f"{self.where or 'scene'}: unknown field(s) {', '.join(map(repr, unknown))} "
                f"(expected: {', '.join(sorted(self.used))})")


def _float(v: int | float, where: str) -> float:
    try:
        return float(v)
    except OverflowError as err:  # an integer beyond the floats
        raise SceneError(f"{where} must be a finite number, got an integer of "
                         f"{len(str(abs(v)))} digits") from err


def _parse_pose(f: _Fields, optical: bool, default: Pose | None = None) -> Pose:
    has = [k for k in ("rotation", "rpy", "rpy_deg", "look_at") if f.has(k)]
    if len(has) > 1:
        raise SceneError(f"{f.where}: give only one of {', '.join(has)}")
    if not f.has("position") and default is not None and not has:
        return default
    pos = f.vec("position", 3)
    if not has:
        return Pose((pos[0], pos[1], pos[2]))
    key = has[0]
    if key == "look_at":
        if not optical:
            raise SceneError(f"{f.where}.look_at is for cameras; give rpy or rotation")
        up = f.vec("up", 3, (0.0, 0.0, 1.0))
        return Pose.look_at(pos, f.vec("look_at", 3), up)
    if key == "rotation":
        q = f.vec("rotation", 4)
        return Pose((pos[0], pos[1], pos[2]), (q[0], q[1], q[2], q[3]))
    rpy = f.vec(key, 3)
    if key == "rpy_deg":
        rpy = tuple(math.radians(v) for v in rpy)
    return Pose.from_rpy(pos, rpy, optical=optical)


def _parse_camera(f: _Fields, default: CameraSpec, depth: bool) -> CameraSpec:
    d = default
    try:
        cam = CameraSpec(
            frame_id=f.str_("frame_id", d.frame_id), width=f.int_("width", d.width),
            height=f.int_("height", d.height), fx=f.num("fx", d.fx), fy=f.num("fy", d.fy),
            cx=f.num("cx", d.cx), cy=f.num("cy", d.cy),
            pose=_parse_pose(f, optical=True, default=d.pose),
            rate_hz=f.num("rate_hz", d.rate_hz),
            distortion=f.vec("distortion", 5, d.distortion),
            depth_range=(_vec2(f.vec("depth_range", 2, d.depth_range))
                         if depth and d.depth_range is not None else None))
    except SceneError as err:
        raise SceneError(f"{f.where}: {err}") from err
    f.done()
    return cam


def _vec2(v: tuple[float, ...]) -> Vec2:
    return (v[0], v[1])


def _vec3(v: tuple[float, ...]) -> Vec3:
    return (v[0], v[1], v[2])


def _parse_object(raw: Any, where: str, catalogue: Mapping[str, ObjectModel]) -> ObjectSpec:
    f = _Fields(raw, where)
    model: ObjectModel | None = None
    if f.has("object"):
        ref = f.str_("object")
        try:
            model = find_model(ref, catalogue)
        except KeyError as err:
            raise SceneError(f"{where}.object: {err.args[0]}") from err
    try:
        name = f.str_("name", model.name if model else None)
        cats_raw = f.raw("categories", list(model.categories) if model else None)
        if cats_raw is None:
            raise SceneError(f"{where}.categories is required (or refer to a catalogue "
                             "object with 'object: NAME')")
        if not isinstance(cats_raw, list) or not all(isinstance(c, str) for c in cats_raw):
            raise SceneError(f"{where}.categories must be a list of strings")
        check_count(len(cats_raw), f"{where}.categories", MAX_CATEGORIES)
        shape_raw = f.str_("shape", model.shape.value if model else None)
        try:
            shape = Shape(shape_raw)
        except ValueError as err:
            raise SceneError(f"{where}.shape: unknown shape {shape_raw!r} (expected one of "
                             f"{', '.join(s.value for s in Shape)})") from err
        size = f.vec("size", 3, model.size if model else None)
        colors_raw = f.raw("colors", [list(c) for c in model.colors] if model else
                           [[200, 200, 200]])
        if not isinstance(colors_raw, list) or not colors_raw:
            raise SceneError(f"{where}.colors must be a non-empty list of [r, g, b]")
        check_count(len(colors_raw), f"{where}.colors", MAX_COLORS)
        colors = tuple(check_color(c, f"{where}.colors[{k}]") for k, c in enumerate(colors_raw))
        if f.has("yaw") and f.has("yaw_deg"):
            raise SceneError(f"{where}: give yaw (radians) or yaw_deg, not both")
        yaw = math.radians(f.num("yaw_deg")) if f.has("yaw_deg") else f.num("yaw", 0.0)
        on = f.raw("on")
        if on is not None and (isinstance(on, bool) or not isinstance(on, int)):
            raise SceneError(f"{where}.on must be an object id or null, got {on!r}")
        spec = ObjectSpec(
            id=f.int_("id"), name=name, categories=tuple(cats_raw), shape=shape,
            size=_vec3(size), position=_vec2(f.vec("position", 2)), yaw=yaw, on=on,
            colors=colors, texture_seed=f.int_("texture_seed", 0),
            dark=f.bool_("dark", model.dark if model else False),
            specular=f.bool_("specular", model.specular if model else False))
    except SceneError as err:
        msg = str(err)
        raise SceneError(msg if msg.startswith(where) else f"{where}.{msg}") from err
    f.done()
    return spec


def from_json_dict(data: Mapping[str, Any],
                   catalogue: Mapping[str, ObjectModel] | None = None) -> SceneSpec:
    """A scene from its file form (parsed YAML/JSON); see ``docs/scene-spec.md``."""
    cat = CATALOGUE if catalogue is None else catalogue
    f = _Fields(data, "")
    fmt = f.raw("format", SCENE_FORMAT)
    if fmt != SCENE_FORMAT:
        raise SceneError(f"format: unsupported scene format {fmt!r} (expected {SCENE_FORMAT!r})")
    name = f.str_("name", "scene")

    def section(key: str, build: Any) -> Any:
        sub = f.sub(key)
        try:
            value = build(sub)
        except SceneError as err:
            msg = str(err)
            raise SceneError(msg if msg.startswith(key) else f"{key}.{msg}") from err
        sub.done()
        return value

    dt, dr, dl, dn = TableSpec(), RoomSpec(), LightingSpec(), NoiseSpec()
    table = section("table", lambda s: TableSpec(
        center=_vec2(s.vec("center", 2, dt.center)), size=_vec2(s.vec("size", 2, dt.size)),
        height=s.num("height", dt.height), thickness=s.num("thickness", dt.thickness),
        leg_size=s.num("leg_size", dt.leg_size), leg_inset=s.num("leg_inset", dt.leg_inset),
        color=s.color("color", dt.color)))
    room = section("room", lambda s: RoomSpec(
        center=_vec2(s.vec("center", 2, dr.center)), size=_vec2(s.vec("size", 2, dr.size)),
        height=s.num("height", dr.height),
        wall_thickness=s.num("wall_thickness", dr.wall_thickness),
        wall_color=s.color("wall_color", dr.wall_color),
        floor_color=s.color("floor_color", dr.floor_color)))
    lighting = section("lighting", lambda s: LightingSpec(
        direction=_vec3(s.vec("direction", 3, dl.direction)),
        ambient=s.num("ambient", dl.ambient), intensity=s.num("intensity", dl.intensity)))

    def build_noise(s: _Fields) -> NoiseSpec:
        kw: dict[str, Any] = {}
        for fname in NoiseSpec.__dataclass_fields__:
            default = getattr(dn, fname)
            if isinstance(default, bool):
                kw[fname] = s.bool_(fname, default)
            elif isinstance(default, int):
                kw[fname] = s.int_(fname, default)
            else:
                kw[fname] = s.num(fname, default)
        return NoiseSpec(**kw)

    noise = section("noise", build_noise)

    def build_sensors(s: _Fields) -> SensorRig:
        d = SensorRig()
        kin = _parse_camera(s.sub("kinect"), d.kinect, depth=True)
        hi = _parse_camera(s.sub("camera_1394"), d.camera_1394, depth=False)
        lf = s.sub("laser")
        dlz = d.laser
        try:
            laser = LaserSpec(
                frame_id=lf.str_("frame_id", dlz.frame_id),
                pose=_parse_pose(lf, optical=False, default=dlz.pose),
                fov_deg=lf.num("fov_deg", dlz.fov_deg), beams=lf.int_("beams", dlz.beams),
                rate_hz=lf.num("rate_hz", dlz.rate_hz),
                range_min=lf.num("range_min", dlz.range_min),
                range_max=lf.num("range_max", dlz.range_max))
        except SceneError as err:
            raise SceneError(f"{lf.where}: {err}") from err
        lf.done()
        return SensorRig(kin, hi, laser, s.num("tf_rate_hz", d.tf_rate_hz))

    sensors = section("sensors", build_sensors)

    raw_objects = f.raw("objects", [])
    if not isinstance(raw_objects, list):
        raise SceneError("objects must be a list")
    check_count(len(raw_objects), "objects", MAX_OBJECTS)
    objects = tuple(_parse_object(o, f"objects[{i}]", cat) for i, o in enumerate(raw_objects))

    raw_dialogue = f.raw("dialogue", [])
    if not isinstance(raw_dialogue, list):
        raise SceneError("dialogue must be a list")
    check_count(len(raw_dialogue), "dialogue", MAX_DIALOGUE_LINES)
    lines = []
    for i, raw in enumerate(raw_dialogue):
        lf = _Fields(raw, f"dialogue[{i}]")
        try:
            lines.append(DialogueLine(lf.num("time_s"), lf.str_("speaker"),  # type: ignore[arg-type]
                                      lf.str_("text"), lf.num("confidence", 1.0)))
        except SceneError as err:
            msg = str(err)
            raise SceneError(msg if msg.startswith("dialogue") else f"dialogue[{i}]: {msg}"
                             ) from err
        lf.done()
    seed = f.int_("seed", 0)
    start_ns = f.int_("start_ns", DEFAULT_START_NS)
    description = f.str_("description", "")
    f.done()
    return SceneSpec(name=name, objects=objects, seed=seed, start_ns=start_ns, table=table,
                     room=room, sensors=sensors, lighting=lighting, noise=noise,
                     dialogue=tuple(lines), description=description)


def builtin_scene_names() -> tuple[str, ...]:
    """Names of the scenes shipped in ``sim/scenes/`` (e.g. ``table1``)."""
    return tuple(sorted(p.stem for p in SCENES_DIR.glob("*.yaml")))


def load_scene(source: str | Path,
               catalogue: Mapping[str, ObjectModel] | None = None) -> SceneSpec:
    """Read a scene from a built-in name (``"table1"``), a ``.yaml``/``.json`` file path,
    or YAML/JSON text.

    A :class:`~pathlib.Path` is always a file; a string is a built-in name if it is one,
    text if it spans several lines or starts with ``{``, a file path otherwise.
    """
    if isinstance(source, Path):
        text, origin = _read(source), str(source)
    elif source in builtin_scene_names():
        path = SCENES_DIR / f"{source}.yaml"
        text, origin = _read(path), f"built-in scene {source!r}"
    elif "\n" in source or source.lstrip().startswith("{"):
        text, origin = source, "scene text"
    else:
        path = Path(source)
        try:
            exists = path.exists()
        except OSError:  # e.g. a name too long for the file system
            exists = False
        if not exists:
            shown = source if len(source) <= 200 else source[:200] + "..."
            raise SceneError(f"no scene file {shown!r} and no built-in scene of that name "
                             f"(built-in: {', '.join(builtin_scene_names()) or 'none'})")
        text, origin = _read(path), str(path)
    return loads(text, catalogue, origin=origin)


def loads(text: str, catalogue: Mapping[str, ObjectModel] | None = None, *,
          origin: str = "scene text") -> SceneSpec:
    """A scene from its YAML or JSON text; errors start with ``origin``."""
    import yaml

    if len(text) > MAX_SCENE_FILE_BYTES:
        raise SceneError(f"{origin}: {len(text)} characters, above the limit of "
                         f"{MAX_SCENE_FILE_BYTES} for a scene")
    data: Any = None
    if text.lstrip().startswith("{"):  # JSON (YAML 1.1 readers reject some JSON strings)
        import json

        try:
            data = json.loads(text)
        except (ValueError, RecursionError):  # JSONDecodeError is a ValueError
            data = None  # a YAML flow mapping, perhaps
    if data is None:
        try:
            data = yaml.load(text, Loader=_loader())  # a SafeLoader subclass
        except (yaml.YAMLError, ValueError) as err:  # ValueError: an int of 4,300+ digits
            detail = " ".join(str(err).split())  # one line
            raise SceneError(f"{origin}: not valid YAML/JSON: {detail}") from err
        except RecursionError as err:
            raise SceneError(f"{origin}: not a scene: nested too deeply") from err
    if not isinstance(data, Mapping):
        raise SceneError(f"{origin}: a scene must be a mapping with at least 'objects'")
    try:
        return from_json_dict(data, catalogue)
    except SceneError as err:
        raise SceneError(f"{origin}: {err}") from err


def _loader() -> Any:
    """A safe YAML loader whose booleans are only true/false (YAML 1.2), so that keys
    and values such as ``on``, ``off``, ``yes`` and ``no`` stay strings."""
    import re

    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when available

    class _Loader(base):  # type: ignore[misc, valid-type]
        pass

    _Loader.yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    _Loader.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
        list("tTfF"))
    return _Loader


def _read(path: Path) -> str:
    try:
        with path.open("rb") as f:
            data = f.read(MAX_SCENE_FILE_BYTES + 1)
    except OSError as err:
        raise SceneError(f"cannot read scene file {str(path)!r}: {err.strerror}") from err
    if len(data) > MAX_SCENE_FILE_BYTES:
        raise SceneError(f"scene file {str(path)!r} is larger than the limit of "
                         f"{MAX_SCENE_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SceneError(f"scene file {str(path)!r} is not UTF-8 text: {err}") from err
