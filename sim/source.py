"""The simulated KeJia as a recording source: ``open_source("sim", scene="table1", seed=7)``.

:class:`SimSource` renders each sensor of a :class:`~sim.scene.SceneSpec` once,
noise-free (objects are static during a session), and draws every frame's noise from
``np.random.default_rng([seed, sensor_index, frame_index])``: frame ``i`` of a sensor is
the same whatever else was produced before it, and the same spec and seed give
byte-identical samples. Capture times start at ``scene.start_ns`` (never the wall clock):
frame ``i`` of a sensor at rate ``f`` is captured at ``start_ns + floor(i * 1e9 / f)``.

Streams: Kinect colour, registered depth and ground truth (objects and instance mask) at
the Kinect's rate (30 Hz), the 1394 image at its rate (15 Hz), the laser at its rate
(40 Hz), ``/tf`` (base_link to every sensor) at the rig's ``tf_rate_hz``, both camera
calibrations at 1 Hz, all of them first at ``start_ns``; dialogue turns at their scripted
times. :meth:`SimSource.samples` yields them in capture-time order, ties broken by the
fixed order of :data:`TOPIC_ORDER`.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from recorder.errors import SourceError
from recorder.samples import (
    CameraInfo,
    ColorImage,
    DepthImage,
    DialogueTurn,
    GroundTruth,
    GroundTruthObject,
    LaserScan,
    Sample,
    Transforms,
)
from recorder.topics import (
    CAMERA1394_CALIBRATION,
    CAMERA1394_IMAGE,
    DIALOGUE,
    KINECT_CALIBRATION,
    KINECT_DEPTH,
    KINECT_RGB,
    LASER_SCAN,
    SIM_GROUND_TRUTH,
    TF,
)
from sim import noise as nz
from sim.errors import SceneError
from sim.limits import MAX_RENDER_BYTES
from sim.render import CameraRender, LaserRender, Renderer
from sim.scene import SceneSpec
from sim.scenefile import load_scene
from sim.sensors import (
    KINECT_V1,
    KinectGeometry,
    LaserModel,
    PinholeCamera,
    sensor_transforms,
)
from sim.stage import lighting_from_spec, scene_primitives
from sim.validate import check_render_memory

__all__ = [
    "CALIBRATION_RATE_HZ",
    "ROBOT",
    "SENSOR_CAMERA1394",
    "SENSOR_KINECT",
    "SENSOR_LASER",
    "TOPIC_ORDER",
    "KinectBase",
    "PrerenderedFrames",
    "SimSource",
    "open_sim_source",
]

ROBOT = "KeJia (simulated)"
CALIBRATION_RATE_HZ = 1.0

# The index of each sensor in its noise generator's seed: [seed, sensor, frame].
SENSOR_KINECT = 0
SENSOR_CAMERA1394 = 1
SENSOR_LASER = 2

TOPIC_ORDER: tuple[str, ...] = (TF, KINECT_CALIBRATION, CAMERA1394_CALIBRATION, KINECT_RGB,
                                KINECT_DEPTH, SIM_GROUND_TRUTH, CAMERA1394_IMAGE, LASER_SCAN,
                                DIALOGUE)
"""The order of samples captured at the same instant."""

_LAST_NS = 2**63 - 1  # the last capture time an int64 holds

_RANK = MappingProxyType({t: i for i, t in enumerate(TOPIC_ORDER)})


def _software_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"kejia {version('kejia')}"
    except PackageNotFoundError:
        return "kejia (not installed)"


def _scene_digest(scene: SceneSpec) -> str:
    """SHA-256 of the scene's canonical JSON form: which exact world was recorded."""
    import hashlib
    import json

    text = json.dumps(scene.to_json_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class _Clock:
    """Capture times of a periodic stream, exact in integer nanoseconds."""

    def __init__(self, start_ns: int, rate_hz: float) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise SourceError(f"a sensor rate must be a positive number of Hz, got {rate_hz}")
        self.start_ns = start_ns
        self._rate = Fraction(rate_hz).limit_denominator(1_000_000)

    def __call__(self, index: int) -> int:
        return self.start_ns + (index * 10**9 * self._rate.denominator) // self._rate.numerator


@dataclass(frozen=True, slots=True, eq=False)
class KinectBase:
    """The Kinect's noise-free render, the static parts of its depth and colour noise
    models, and the (read-only) instance mask every ground-truth sample shares."""

    render: CameraRender
    depth: nz.KinectDepthBase
    color: nz.ColorNoiseBase
    instance: np.ndarray


class SimSource:
    """A simulated KeJia session of ``scene``; implements :class:`recorder.sources.Source`.

    ``seed`` overrides the scene's seed (noise only: the world is the spec's).
    ``kinect_supersample`` / ``camera1394_supersample`` are the rays per pixel side of the
    colour renders (1 by default: mip-mapped textures do not alias, and the optical blur
    of the noise model softens the silhouettes; 2 gives anti-aliased edges at four times the
    rendering cost). Rendering happens lazily, once per
    sensor, on the first frame asked for. ``topics`` restricts :meth:`samples` to some of
    :data:`TOPIC_ORDER` (the others are not produced at all).
    """

    def __init__(self, scene: SceneSpec, seed: int | None = None, *,
                 kinect_supersample: int = 1, camera1394_supersample: int = 1,
                 topics: Iterable[str] | None = None,
                 kinect_geometry: KinectGeometry = KINECT_V1) -> None:
        if not isinstance(scene, SceneSpec):
            raise SourceError(f"SimSource needs a SceneSpec, got {type(scene).__name__}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)
                                 or seed < 0):
            raise SourceError(f"seed must be an integer >= 0, got {seed!r}")
        for name, ss in (("kinect_supersample", kinect_supersample),
                         ("camera1394_supersample", camera1394_supersample)):
            if isinstance(ss, bool) or not isinstance(ss, int) or not 1 <= ss <= 4:
                raise SourceError(f"{name} must be an integer from 1 to 4, got {ss!r}")
        check_render_memory(scene, kinect_supersample, camera1394_supersample)
        self.scene = scene
        self.seed = scene.seed if seed is None else seed
        if topics is None:
            self.topics: frozenset[str] = frozenset(TOPIC_ORDER)
        else:
            self.topics = frozenset(topics)
            unknown = sorted(self.topics - set(TOPIC_ORDER))
            if unknown:
                raise SourceError(f"the simulator has no topic {', '.join(unknown)} "
                                  f"(it produces {', '.join(TOPIC_ORDER)})")
        self._ss_kinect = kinect_supersample
        self._ss_1394 = camera1394_supersample
        self._geometry = kinect_geometry
        rig = scene.sensors
        self.kinect_camera = PinholeCamera.from_spec(rig.kinect)
        self.camera1394 = PinholeCamera.from_spec(rig.camera_1394)
        self.laser = LaserModel.from_spec(rig.laser)
        self._clocks = {
            SENSOR_KINECT: _Clock(scene.start_ns, rig.kinect.rate_hz),
            SENSOR_CAMERA1394: _Clock(scene.start_ns, rig.camera_1394.rate_hz),
            SENSOR_LASER: _Clock(scene.start_ns, rig.laser.rate_hz),
        }
        self._tf_clock = _Clock(scene.start_ns, rig.tf_rate_hz)
        self._calib_clock = _Clock(scene.start_ns, CALIBRATION_RATE_HZ)
        self._objects: tuple[GroundTruthObject, ...] = scene.ground_truth_objects()
        self._renderer: Renderer | None = None
        self._kinect: KinectBase | None = None
        self._c1394: nz.ColorNoiseBase | None = None
        self._laser: LaserRender | None = None
        self._last_kinect: tuple[int, tuple[ColorImage, DepthImage, GroundTruth]] | None = None

    # ----------------------------------------------------------------- Source protocol

    @property
    def metadata(self) -> Mapping[str, str]:
        s = self.scene
        return {
            "robot": ROBOT,
            "session": f"{s.name}-seed{self.seed}",
            "scene": s.name,
            "seed": str(self.seed),
            "software": _software_version(),
            "source": "sim",
            "start_ns": str(s.start_ns),
            "noise": "on" if s.noise.enabled else "off",
            "scene_sha256": _scene_digest(s),
            "description": s.description,
        }

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]:
        """Every sample captured in ``[start_ns, start_ns + duration_s)``, in order."""
        for _, topic, index in self.schedule(duration_s):
            yield topic, self.sample(topic, index)

    # ----------------------------------------------------------------- schedule

    def end_ns(self, duration_s: float) -> int | None:
        if not (isinstance(duration_s, int | float) and not isinstance(duration_s, bool)) \
                or math.isnan(duration_s) or duration_s < 0:
            raise SourceError(f"duration must be a number of seconds >= 0, got {duration_s!r}")
        if math.isinf(duration_s):
            return None  # until the consumer stops
        limit_s = (_LAST_NS - self.scene.start_ns) / 1e9
        if duration_s > limit_s:
            raise SourceError(f"duration {duration_s:g} s is beyond the limit of {limit_s:.0f} s "
                              "(capture times are int64 nanoseconds)")
        return self.scene.start_ns + round(duration_s * 1e9)

    def schedule(self, duration_s: float) -> Iterator[tuple[int, str, int]]:
        """``(capture_ns, topic, index)`` of every sample, in the order :meth:`samples` yields
        them (``index`` is the frame number on periodic topics, the line on ``/dialogue``)."""
        end = self.end_ns(duration_s)

        def periodic(clock: _Clock, topics: tuple[str, ...]) -> Iterator[tuple[int, int, int,
                                                                                  str]]:
            i = 0
            while True:
                t = clock(i)
                if end is not None and t >= end:
                    return
                for topic in topics:
                    yield t, _RANK[topic], i, topic
                i += 1

        def dialogue() -> Iterator[tuple[int, int, int, str]]:
            lines = sorted(enumerate(self.scene.dialogue),
                           key=lambda kv: (kv[1].capture_ns(self.scene.start_ns), kv[0]))
            for k, line in lines:
                t = line.capture_ns(self.scene.start_ns)
                if end is not None and t >= end:
                    return
                yield t, _RANK[DIALOGUE], k, DIALOGUE

        streams = [
            periodic(self._tf_clock, (TF,)),
            periodic(self._calib_clock, (KINECT_CALIBRATION, CAMERA1394_CALIBRATION)),
            periodic(self._clocks[SENSOR_KINECT], (KINECT_RGB, KINECT_DEPTH, SIM_GROUND_TRUTH)),
            periodic(self._clocks[SENSOR_CAMERA1394], (CAMERA1394_IMAGE,)),
            periodic(self._clocks[SENSOR_LASER], (LASER_SCAN,)),
            dialogue(),
        ]
        for t, _, i, topic in heapq.merge(*streams):
            if topic in self.topics:
                yield t, topic, i

    def sample(self, topic: str, index: int) -> Sample:
        """The sample number ``index`` of ``topic`` (see :meth:`schedule`)."""
        if topic in (KINECT_RGB, KINECT_DEPTH, SIM_GROUND_TRUTH):
            rgb, depth, gt = self.kinect_frame(index)
            return rgb if topic == KINECT_RGB else depth if topic == KINECT_DEPTH else gt
        makers: dict[str, Callable[[int], Sample]] = {
            CAMERA1394_IMAGE: self.camera1394_frame,
            LASER_SCAN: self.laser_scan,
            TF: self.transforms,
            KINECT_CALIBRATION: self.kinect_calibration,
            CAMERA1394_CALIBRATION: self.camera1394_calibration,
            DIALOGUE: self.dialogue_turn,
        }
        try:
            make = makers[topic]
        except KeyError as err:
            raise SourceError(f"the simulator has no topic {topic!r} "
                              f"(it produces {', '.join(TOPIC_ORDER)})") from err
        return make(index)

    # ----------------------------------------------------------------- frames

    def _rng(self, sensor: int, index: int) -> np.random.Generator:
        if index < 0:
            raise SourceError(f"frame index must be >= 0, got {index}")
        return np.random.default_rng([self.seed, sensor, index])

    @property
    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer(scene_primitives(self.scene),
                                      lighting_from_spec(self.scene.lighting))
        return self._renderer

    def kinect_base(self) -> KinectBase:
        """The noise-free Kinect render and the static part of its noise models."""
        if self._kinect is None:
            spec, noise = self.scene.sensors.kinect, self.scene.noise
            r = self.renderer.render_camera(self.kinect_camera, spec.pose, self._ss_kinect)
            g = self._geometry
            visible = (self.renderer.visible_from(r.points, tuple(g.projector_position(spec.pose)))
                       & self.renderer.visible_from(r.points,
                                                    tuple(g.ir_camera_position(spec.pose))))
            depth_range = spec.depth_range or (0.5, 4.5)
            depth = nz.prepare_kinect_depth(r.depth, r.cos_incidence, r.ir_reflectance,
                                            r.specular, visible, depth_range, noise)
            color = nz.prepare_color(r.color, noise.rgb_sigma, nz.KINECT_BLUR_PX, noise.enabled)
            inst = r.instance.copy()
            inst.flags.writeable = False
            self._kinect = KinectBase(r, depth, color, inst)
        return self._kinect

    def camera1394_base(self) -> nz.ColorNoiseBase:
        if self._c1394 is None:
            spec, noise = self.scene.sensors.camera_1394, self.scene.noise
            r = self.renderer.render_camera(self.camera1394, spec.pose, self._ss_1394)
            self._c1394 = nz.prepare_color(r.color, noise.camera_1394_sigma,
                                           nz.CAMERA1394_BLUR_PX, noise.enabled)
        return self._c1394

    def laser_base(self) -> LaserRender:
        if self._laser is None:
            self._laser = self.renderer.render_laser(self.laser, self.scene.sensors.laser.pose)
        return self._laser

    def kinect_frame(self, index: int) -> tuple[ColorImage, DepthImage, GroundTruth]:
        """Kinect frame ``index``: colour, registered depth and the ground truth."""
        if self._last_kinect is not None and self._last_kinect[0] == index:
            return self._last_kinect[1]
        base = self.kinect_base()
        rng = self._rng(SENSOR_KINECT, index)
        t = self._clocks[SENSOR_KINECT](index)
        frame = self.scene.sensors.kinect.frame_id
        rgb = nz.color_noise(base.color, rng)
        depth = nz.kinect_depth(base.depth, rng)
        out = (ColorImage(t, frame, rgb), DepthImage(t, frame, depth),
               GroundTruth(t, frame, self._objects, base.instance))
        self._last_kinect = (index, out)
        return out

    def camera1394_frame(self, index: int) -> ColorImage:
        base = self.camera1394_base()
        img = nz.color_noise(base, self._rng(SENSOR_CAMERA1394, index))
        return ColorImage(self._clocks[SENSOR_CAMERA1394](index),
                          self.scene.sensors.camera_1394.frame_id, img)

    def laser_scan(self, index: int) -> LaserScan:
        base = self.laser_base()
        m = self.laser
        ranges = nz.laser_noise(base.ranges, base.cos_incidence, self.scene.noise,
                                self._rng(SENSOR_LASER, index), m.range_min, m.range_max)
        intensity = np.where(np.isfinite(ranges),
                             1000.0 * base.ir_reflectance * base.cos_incidence, 0.0)
        return LaserScan(self._clocks[SENSOR_LASER](index), self.scene.sensors.laser.frame_id,
                         m.angle_min, m.angle_increment, ranges, intensity.astype(np.float32),
                         m.range_min, m.range_max)

    def transforms(self, index: int) -> Transforms:
        return sensor_transforms(self.scene, self._tf_clock(index))

    def kinect_calibration(self, index: int) -> CameraInfo:
        return self.kinect_camera.camera_info(self._calib_clock(index),
                                              self.scene.sensors.kinect.frame_id)

    def camera1394_calibration(self, index: int) -> CameraInfo:
        return self.camera1394.camera_info(self._calib_clock(index),
                                           self.scene.sensors.camera_1394.frame_id)

    def dialogue_turn(self, index: int) -> DialogueTurn:
        try:
            line = self.scene.dialogue[index]
        except IndexError as err:
            raise SourceError(f"scene {self.scene.name!r} has no dialogue line {index}") from err
        return DialogueTurn(line.capture_ns(self.scene.start_ns), str(line.speaker.value),
                            line.text, line.confidence)

    # ----------------------------------------------------------------- benchmarks

    def prerender(self, frames: int) -> PrerenderedFrames:
        """``frames`` distinct noisy frames of every camera and the laser, kept in memory."""
        if frames < 1:
            raise SourceError(f"prerender needs at least one frame, got {frames}")
        rig = self.scene.sensors
        # colour, depth (uint16) and the shared mask; the 1394 colour; ranges and intensities
        per_frame = (rig.kinect.width * rig.kinect.height * 5
                     + rig.camera_1394.width * rig.camera_1394.height * 3 + rig.laser.beams * 8)
        if frames * per_frame > MAX_RENDER_BYTES:
            raise SourceError(f"prerender: {frames} frames take {frames * per_frame / 2**30:.1f} "
                              f"GiB, above the limit of {MAX_RENDER_BYTES / 2**30:g} GiB")
        return PrerenderedFrames(
            self,
            tuple(self.kinect_frame(i) for i in range(frames)),
            tuple(self.camera1394_frame(i) for i in range(frames)),
            tuple(self.laser_scan(i) for i in range(frames)))


@dataclass(frozen=True, slots=True, eq=False)
class PrerenderedFrames:
    """A few pre-rendered frames per sensor, replayed cyclically on the full schedule.

    :meth:`samples` yields what :meth:`SimSource.samples` would, except that sensor frame
    ``i`` reuses the pixels of frame ``i % n`` (re-stamped with frame ``i``'s capture time):
    a cheap, memory-bounded stand-in for long recordings and writer benchmarks.
    """

    source: SimSource
    kinect: tuple[tuple[ColorImage, DepthImage, GroundTruth], ...]
    camera1394: tuple[ColorImage, ...]
    laser: tuple[LaserScan, ...]

    @property
    def metadata(self) -> Mapping[str, str]:
        return {**self.source.metadata, "prerendered_frames": str(len(self.kinect))}

    def samples(self, duration_s: float) -> Iterator[tuple[str, Sample]]:
        src = self.source
        kin = (KINECT_RGB, KINECT_DEPTH, SIM_GROUND_TRUTH)
        for t, topic, i in src.schedule(duration_s):
            sample: Any
            if topic in kin:
                sample = self.kinect[i % len(self.kinect)][kin.index(topic)]
            elif topic == CAMERA1394_IMAGE:
                sample = self.camera1394[i % len(self.camera1394)]
            elif topic == LASER_SCAN:
                sample = self.laser[i % len(self.laser)]
            else:
                yield topic, src.sample(topic, i)
                continue
            yield topic, (sample if sample.capture_ns == t else replace(sample, capture_ns=t))


def open_sim_source(scene: SceneSpec | str | Path = "table1", seed: int | None = None,
                    **options: Any) -> SimSource:
    """The ``sim`` source factory: ``scene`` is a :class:`SceneSpec`, a scene file path or
    a built-in scene name (``"table1"``); ``seed`` overrides the scene's seed; the other
    options are :class:`SimSource`'s (text values, as from the command line, are parsed:
    ``seed=3``, ``kinect_supersample=2``, ``topics=/kinect/rgb,/kinect/depth``), and
    ``rates`` overrides the scene's sensor rates (:func:`with_rates`; as text
    ``kinect=5,camera1394=2,laser=10,tf=1``)."""
    if not isinstance(scene, SceneSpec):
        try:
            scene = load_scene(scene)
        except SceneError as err:
            raise SourceError(f"sim source: {err}") from err
    rates = options.pop("rates", None)
    if rates is not None:
        scene = with_rates(scene, _parse_rates(rates) if isinstance(rates, str) else rates)
    # options given as text (``kejia record --source-option KEY=VALUE``)
    if isinstance(seed, str):
        seed = _int_option("seed", seed)
    for key in ("kinect_supersample", "camera1394_supersample"):
        if isinstance(options.get(key), str):
            options[key] = _int_option(key, options[key])
    if isinstance(options.get("topics"), str):
        options["topics"] = [t.strip() for t in options["topics"].split(",") if t.strip()]
    try:
        return SimSource(scene, seed, **options)
    except TypeError as err:
        raise SourceError(f"sim source: {err}") from err


# what the source produces, for a registry user that must know before opening it
# (``kejia record --robot``: a simulator device without a ``topics`` list)
open_sim_source.default_topics = TOPIC_ORDER  # type: ignore[attr-defined]


RATE_KEYS = ("kinect", "camera1394", "laser", "tf")
"""The sensors whose rate :func:`with_rates` sets."""


def with_rates(scene: SceneSpec, rates: Mapping[str, float]) -> SceneSpec:
    """``scene`` with some sensor rates (Hz) replaced, keyed by :data:`RATE_KEYS`.

    A lower rate keeps every other property of the session (poses, noise, dialogue
    times): it is how small sample recordings are made of a full scene.
    """
    unknown = sorted(set(rates) - set(RATE_KEYS))
    if unknown:
        raise SourceError(f"sim source: unknown sensor(s) {unknown} in rates "
                          f"(expected some of {', '.join(RATE_KEYS)})")
    for key, hz in rates.items():
        if not float(hz) > 0:
            raise SourceError(f"sim source: the rate of {key} must be positive, got {hz}")
    s = scene.sensors
    key = ""
    try:
        key = "kinect"
        kinect = replace(s.kinect, rate_hz=float(rates.get(key, s.kinect.rate_hz)))
        key = "camera1394"
        camera = replace(s.camera_1394, rate_hz=float(rates.get(key, s.camera_1394.rate_hz)))
        key = "laser"
        laser = replace(s.laser, rate_hz=float(rates.get(key, s.laser.rate_hz)))
        key = "tf"
        sensors = replace(s, kinect=kinect, camera_1394=camera, laser=laser,
                          tf_rate_hz=float(rates.get(key, s.tf_rate_hz)))
        return replace(scene, sensors=sensors)
    except SceneError as err:
        raise SourceError(f"sim source: rates: {key}: {err}") from err


def _parse_rates(text: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        key, sep, value = part.partition("=")
        if not sep:
            raise SourceError(f"sim source: rates takes SENSOR=HZ pairs, got {part!r}")
        try:
            out[key.strip()] = float(value)
        except ValueError as err:
            raise SourceError(f"sim source: the rate of {key.strip()} must be a number, "
                              f"got {value!r}") from err
    return out


def _int_option(key: str, text: str) -> int:
    try:
        return int(text)
    except ValueError as err:
        raise SourceError(f"sim source: {key} must be an integer, got {text!r}") from err

