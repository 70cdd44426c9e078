"""A recording and everything the pipeline made of it, stage by stage, in rerun.

:func:`view_recording` logs, on the ``mcap_log_time`` and ``frame`` timelines
(:mod:`replay.rerun_sink`):

- the sensors (:class:`SensorLogger`): the transform tree under ``world`` (an entity per
  frame, ``world/base_link/<child>``: ``Transform3D`` from its parent), each camera's
  ``Pinhole`` on its frame's entity, the Kinect colour image (``.../kinect_rgb/rgb``), its
  depth as a ``DepthImage`` in millimetres (``meter`` 1000, ``.../kinect_rgb/depth``), the
  1394 image (``.../camera1394/image``), the laser scan as points in its frame
  (``.../laser/scan``), the recorded dialogue (``dialogue/log``), and the simulator's
  ground-truth boxes where a recording has them (``world/base_link/ground_truth``);
- perception (:class:`ViewPerceptionSource`, the replay's ``perception`` KB source that
  also logs its :class:`~pipeline.perception.frame.PerceptionFrame`): the cloud in
  ``base_link`` (every ``cloud_step``-th pixel, coloured), the table's plane and extent,
  the objects as boxes with id, name and a colour per category, recognition boxes and
  scores on both images, rejected candidates with their reason, per-stage timings as
  scalars (``timings/perception/<stage>``, seconds: not deterministic, not golden);
- the replay's outputs (:class:`~replay.rerun_sink.RerunSink`), and a default blueprint.

The recording id is derived from the input files and configuration and nothing reads the
wall clock; rerun 0.41 itself stamps row and chunk ids (TUIDs) with the wall clock, so two
runs give files that ``rerun rrd compare`` finds equal but not equal bytes
(``docs/viewing.md``).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from recorder.logformat import DECODERS, decode, parse_message
from recorder.reading import read_messages
from recorder.samples import (
    CameraInfo,
    ColorImage,
    DepthImage,
    DialogueTurn,
    GroundTruth,
    LaserScan,
    Transforms,
)
from recorder.scan import file_buffer
from recorder.topics import (
    BASE_LINK,
    CAMERA1394_FRAME,
    CAMERA1394_IMAGE,
    DIALOGUE,
    KINECT_DEPTH,
    KINECT_FRAME,
    KINECT_RGB,
    SIM_GROUND_TRUTH,
    TF,
)
from replay.engine import ReplayConfig, ReplayResult, run_replay
from replay.kbsource import KBSource, PerceptionSource, make_kb_source
from replay.reader import Recording, open_recording
from replay.rerun_columns import ColumnLog
from replay.rerun_sink import (
    LOG_TIMELINE,
    CameraView,
    FrameIndex,
    RerunSink,
    category_color,
    new_stream,
    recording_id,
    set_times,
)
from replay.sensors import transform_matrix

__all__ = [
    "LIVE_MODES",
    "RAW_TOPICS",
    "SensorLogger",
    "ViewPerceptionSource",
    "ViewRun",
    "blueprint",
    "live_view",
    "rerun_log",
    "view_recording",
    "write_rrd",
]

WORLD = "world"
RAW_TOPICS = (KINECT_RGB, KINECT_DEPTH, CAMERA1394_IMAGE, SIM_GROUND_TRUTH)
"""Topics logged from their parsed messages, without decoding the images."""
CLOUD_STEP = 4
"""Every this-many-th pixel (in both directions) of the Kinect depth goes into the logged
cloud (count; 4: 1/16 of the pixels, ~19,000 points at 640x480)."""


@dataclass(slots=True)
class SensorLogger:
    """Logs the sensor messages of a recording (see the module docstring)."""

    stream: rr.RecordingStream
    frames: FrameIndex
    parents: dict[str, str] = field(default_factory=dict)
    cameras: dict[str, CameraView] = field(default_factory=dict)
    poses: dict[str, np.ndarray] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    timings: bool = True
    """Log perception's per-stage timings (measurements: they differ between runs)."""
    columns: ColumnLog = field(default_factory=ColumnLog)
    """The sensor rows, sent one chunk per entity (:mod:`replay.rerun_columns`)."""

    def path(self, frame_id: str) -> str:
        """The entity of a coordinate frame: its chain of parents under ``world``."""
        parts, seen = [frame_id or BASE_LINK], set()
        while parts[-1] in self.parents and parts[-1] not in seen:
            seen.add(parts[-1])
            parts.append(self.parents[parts[-1]])
        return "/".join([WORLD, *reversed(parts)])

    def log_recording(self, recording: Recording, tick: Any = None) -> None:
        """Every sensor message of ``recording``, read in one pass: the images and ground
        truth as recorded (:meth:`_log_raw`), the rest decoded; the transform tree and the
        Kinect frame times are taken first. The rows are sent one chunk per entity."""
        items = sorted((item for path in recording.paths
                        for item in self._read(path, recording.skip_damaged)),
                       key=lambda i: (i[1], i[0], i[4]))
        for topic, _, msg, metadata, _ in items:
            if topic == TF:
                sample = decode(msg, metadata)
                for t in sample.transforms if isinstance(sample, Transforms) else ():
                    self.parents.setdefault(t.child_frame_id, t.parent_frame_id)
                    self.poses.setdefault(t.child_frame_id, transform_matrix(t))
        self.frames.times.extend(sorted(t for topic, t, *_ in items if topic == KINECT_DEPTH))
        self.stream.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for topic, log_ns, msg, metadata, _ in items:
            if topic in RAW_TOPICS:
                self._log_raw(topic, log_ns, msg, metadata)
            else:
                self.log(topic, decode(msg, metadata), log_ns)
            if tick is not None:
                tick(1)
        self.send()

    @staticmethod
    def _read(path: Path, skip_damaged: bool) -> list[tuple[str, int, Any, Any, int]]:
        """The messages of the log format in one file, parsed (not decoded): topic, log
        time, message, channel metadata, sequence."""
        out = []
        with open(path, "rb") as f:
            for schema, channel, message in read_messages(file_buffer(f), path,
                                                          skip_damaged=skip_damaged):
                name = schema.name if schema is not None else ""
                if name in DECODERS:  # mirrors (foxglove.Log) and foreign schemas: not shown
                    out.append((channel.topic, message.log_time,
                                parse_message(name, message.data), channel.metadata,
                                message.sequence))
        return out

    def _log(self, path: str, item: Any) -> None:
        self.stream.log(path, item)
        self.counts[path] = self.counts.get(path, 0) + 1

    def _add(self, path: str, archetype: Any, log_ns: int, mono: dict[str, Any] | None = None,
             many: dict[str, Any] | None = None) -> None:
        """A row kept for :meth:`send` (one ``send_columns`` per entity)."""
        self.columns.add(path, archetype, log_ns, self.frames.at(log_ns), mono, many)
        self.counts[path] = self.counts.get(path, 0) + 1

    def send(self) -> None:
        """Send the rows kept by :meth:`log` and :meth:`_log_raw`."""
        self.columns.send(self.stream)

    def log(self, topic: str, sample: Any, log_ns: int) -> None:
        """One decoded sensor message (kept as a row; :meth:`send` sends them)."""
        if isinstance(sample, Transforms):
            for t in sample.transforms:
                self._add(self.path(t.child_frame_id), rr.Transform3D, log_ns,
                          {"translation": t.translation, "quaternion": t.rotation})
        elif isinstance(sample, CameraInfo):
            self._pinhole(sample, log_ns)
        elif isinstance(sample, DepthImage):
            set_times(self.stream, log_ns, self.frames.at(log_ns))
            self._log(f"{self.path(sample.frame_id)}/depth",
                      rr.DepthImage(sample.data, meter=1000.0))
        elif isinstance(sample, ColorImage):
            set_times(self.stream, log_ns, self.frames.at(log_ns))
            leaf = "rgb" if topic == KINECT_RGB else "image"
            self._log(f"{self.path(sample.frame_id)}/{leaf}", rr.Image(sample.data))
        elif isinstance(sample, LaserScan):
            r = np.asarray(sample.ranges, np.float64)
            a = sample.angle_min + sample.angle_increment * np.arange(r.size)
            ok = np.isfinite(r) & (r >= sample.range_min) & (r <= sample.range_max)
            n = int(ok.sum())
            pts = np.stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok]), np.zeros(n)], axis=1)
            self._add(f"{self.path(sample.frame_id)}/scan", rr.Points3D, log_ns,
                      {"radii": 0.01, "colors": 0xFF5050FF},
                      {"positions": pts.astype(np.float32)})
        elif isinstance(sample, DialogueTurn) and topic == DIALOGUE:
            self._add("dialogue/log", rr.TextLog, log_ns, {
                "text": f"{sample.speaker}: {sample.text}",
                "level": "INFO" if sample.speaker == "user" else "DEBUG"})
        elif isinstance(sample, GroundTruth):
            obj = sample.objects
            self._add(f"{WORLD}/{BASE_LINK}/ground_truth", rr.Boxes3D, log_ns,
                      {"show_labels": False, "colors": 0xA0A0A0FF}, {
                          "centers": np.asarray([o.position for o in obj],
                                                np.float32).reshape(-1, 3),
                          "half_sizes": np.asarray([o.size for o in obj],
                                                   np.float32).reshape(-1, 3) / 2,
                          "quaternions": np.asarray([o.rotation for o in obj],
                                                    np.float32).reshape(-1, 4),
                          "labels": [f"{o.id} {o.name}" for o in obj]})

    def _log_raw(self, topic: str, log_ns: int, msg: Any, metadata: Any) -> None:
        """JPEG colour and PNG depth logged encoded (rerun decodes them; nothing is decoded
        or re-encoded here), other encodings decoded; ground truth without its instance
        mask (only the boxes are shown)."""
        fmt = getattr(msg, "format", "")
        if topic == SIM_GROUND_TRUTH:
            msg.instance_mask_png = b""
        if topic == SIM_GROUND_TRUTH or fmt not in ("jpeg", "png"):
            self.log(topic, decode(msg, metadata), log_ns)
            return
        media = f"image/{fmt}"
        if topic == KINECT_DEPTH:
            self._add(f"{self.path(msg.frame_id)}/depth", rr.EncodedDepthImage, log_ns, {
                "blob": np.frombuffer(msg.data, np.uint8), "media_type": media,
                "meter": 1000.0})
        else:
            leaf = "rgb" if topic == KINECT_RGB else "image"
            self._add(f"{self.path(msg.frame_id)}/{leaf}", rr.EncodedImage, log_ns,
                      {"blob": np.frombuffer(msg.data, np.uint8), "media_type": media})

    def _pinhole(self, info: CameraInfo, log_ns: int) -> None:
        k = np.asarray(info.k, np.float64).reshape(3, 3)
        path = self.path(info.frame_id)
        self._add(path, rr.Pinhole, log_ns, {
            "image_from_camera": k, "resolution": (info.width, info.height),
            "camera_xyz": rr.ViewCoordinates.RDF, "image_plane_distance": 0.3})
        pose = self._pose(info.frame_id)
        if pose is not None and info.frame_id not in self.cameras:
            leaf = "rgb" if info.frame_id == KINECT_FRAME else "image"
            self.cameras[info.frame_id] = CameraView(f"{path}/{leaf}", k, info.width,
                                                     info.height, pose)

    def _pose(self, frame_id: str) -> np.ndarray | None:
        """The pose of ``frame_id`` in ``base_link`` (the first transforms: a static rig)."""
        m, f = np.eye(4), frame_id
        while f != BASE_LINK:
            if f not in self.poses:
                return None
            m, f = self.poses[f] @ m, self.parents[f]
        return m


class ViewPerceptionSource(PerceptionSource):
    """The ``perception`` KB source, logging each :class:`PerceptionFrame` it computes."""

    def __init__(self, sensors: SensorLogger, **options: Any) -> None:
        super().__init__(**options)
        self.sensors = sensors
        self.frames_logged = 0

    def compute(self, obs: Any) -> Any:
        bundle = obs.data.bundle()
        frame = self._perceiver.step(bundle)
        set_times(self.sensors.stream, obs.log_ns, self.sensors.frames.at(obs.log_ns))
        _log_perception(self.sensors, bundle, frame)
        self.frames_logged += 1
        return frame.kb


def _log_perception(s: SensorLogger, bundle: Any, frame: Any) -> None:
    base = f"{WORLD}/{BASE_LINK}/perception"
    d = bundle.depth_m[::CLOUD_STEP, ::CLOUD_STEP]
    rgb = bundle.rgb[::CLOUD_STEP, ::CLOUD_STEP]
    v, u = np.mgrid[0:bundle.depth_m.shape[0]:CLOUD_STEP, 0:bundle.depth_m.shape[1]:CLOUD_STEP]
    ok = np.isfinite(d) & (d > 0)
    cam = bundle.camera
    z = d[ok].astype(np.float64)
    pts = np.stack([(u[ok] - cam.cx) * z / cam.fx, (v[ok] - cam.cy) * z / cam.fy, z], axis=1)
    if bundle.camera_to_base is not None:
        t = bundle.camera_to_base
        pts = pts @ t[:3, :3].T + t[:3, 3]
    s._log(f"{base}/cloud", rr.Points3D(pts.astype(np.float32), colors=rgb[ok], radii=0.003))
    plane = frame.plane
    if plane is not None:
        h = plane.height
        lo, hi = np.asarray(plane.extent_min), np.asarray(plane.extent_max)
        s._log(f"{base}/table", rr.Boxes3D(
            centers=[((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, h)],
            sizes=[(hi[0] - lo[0], hi[1] - lo[1], 0.002)],
            labels=[f"table: {plane.inliers} inliers, tilt {plane.tilt_deg:.1f} deg"],
            colors=(90, 160, 255)))
        if len(plane.hull):
            ring = np.vstack([plane.hull, plane.hull[:1]])
            s._log(f"{base}/table/outline", rr.LineStrips3D(
                [np.column_stack([ring, np.full(len(ring), h)])], colors=(90, 160, 255)))
    objs = frame.objects
    s._log(f"{base}/objects", rr.Boxes3D(
        centers=np.asarray([o.center for o in objs], np.float32).reshape(-1, 3),
        sizes=np.asarray([o.size for o in objs], np.float32).reshape(-1, 3),
        labels=[f"{o.id} {o.name}" for o in objs],
        colors=np.asarray([category_color(o.categories[0] if o.categories else "")
                           for o in objs], np.uint8).reshape(-1, 3), show_labels=True))
    for cam_frame, attr in ((KINECT_FRAME, "mask"), (CAMERA1394_FRAME, "hires_mask")):
        view = s.cameras.get(cam_frame)
        if view is None:
            continue
        rects, labels = [], []
        for o in objs:
            mask = getattr(o, attr)
            if mask is None or not mask.any():
                continue
            ys, xs = np.nonzero(mask)
            rects.append((xs.min(), ys.min(), xs.max() + 1, ys.max() + 1))
            rec = o.recognition
            labels.append(f"{o.id} {o.name}" + ("" if rec is None else f" {rec.score:.0f}"))
        s._log(f"{view.image_path}/recognition", rr.Boxes2D(
            array=np.asarray(rects, np.float32).reshape(-1, 4),
            array_format=rr.Box2DFormat.XYXY, labels=labels))
    lines = [f"{r.stage}: {r.what}: {r.reason}" for r in frame.rejections]
    lines += [f"recognition: object {o.id}: {o.recognition.candidate} rejected: "
              f"{o.recognition.rejected}" for o in objs
              if o.recognition is not None and o.recognition.rejected]
    for line in lines:
        s._log("perception/rejected", rr.TextLog(line, level="WARN"))
    for stage, seconds in sorted(frame.timings.items()) if s.timings else ():
        s._log(f"timings/perception/{stage}", rr.Scalars([float(seconds)]))


def blueprint(sensors: SensorLogger) -> rrb.Blueprint:
    """The default layout: the 3D scene, both cameras, the KB graph and the texts."""
    kinect = sensors.path(KINECT_FRAME)
    hires = sensors.path(CAMERA1394_FRAME)
    root = rrb.Horizontal(
        rrb.Vertical(
            rrb.Spatial3DView(name="scene (base_link)", origin=WORLD,
                              contents=["+ $origin/**", f"- {kinect}/depth"],
                              eye_controls=_eye(sensors)),
            rrb.Horizontal(
                rrb.Spatial2DView(name="Kinect RGB", origin=kinect,
                                  contents=["$origin/rgb/**"]),
                rrb.Spatial2DView(name="Kinect depth", origin=kinect,
                                  contents=["$origin/depth"]),
                rrb.Spatial2DView(name="1394 camera", origin=hires)),
            row_shares=[3, 2]),
        rrb.Vertical(
            rrb.GraphView(name="KB graph", origin="kb/graph"),
            rrb.Tabs(rrb.TextDocumentView(name="KB table", origin="kb/table"),
                     rrb.TextDocumentView(name="parse", origin="language/parse"),
                     rrb.TextDocumentView(name="dialogue state", origin="dialogue/state"),
                     rrb.TextDocumentView(name="plan", origin="planning/plan")),
            rrb.TextLogView(name="dialogue and log", origin="/",
                            contents=["dialogue/**", "language/**", "planning/steps",
                                      "perception/**", "replay/**"]),
            rrb.TimeSeriesView(name="timings (s)", origin="timings")),
        column_shares=[3, 2])
    _stable_ids(root, [0])
    return rrb.Blueprint(root, rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="collapsed", timeline=LOG_TIMELINE))


def _eye(sensors: SensorLogger) -> rrb.EyeControls3D | None:
    """The 3D view's eye: behind and above the Kinect, looking 1 m along its optical axis
    (the depth image is left out of the 3D view: the cloud of perception shows it)."""
    view = sensors.cameras.get(KINECT_FRAME)
    if view is None:
        return None
    pos, axis = view.camera_to_base[:3, 3], view.camera_to_base[:3, 2]
    side = np.cross(axis, (0.0, 0.0, 1.0))
    eye = pos - 0.7 * axis + 0.4 * side + np.array([0.0, 0.0, 0.5])
    return rrb.EyeControls3D(position=eye.tolist(), look_target=(pos + axis).tolist(),
                             eye_up=(0.0, 0.0, 1.0))


def _stable_ids(part: Any, counter: list[int]) -> None:
    """Views and containers get ids from their place in the layout instead of random
    UUIDs, so that the blueprint is the same in every run."""
    counter[0] += 1
    part.id = uuid.uuid5(uuid.NAMESPACE_URL, f"kejia-view/{counter[0]}")
    if isinstance(part, rrb.Container):
        for child in part.contents:
            if isinstance(child, rrb.Container | rrb.View):
                _stable_ids(child, counter)


@dataclass(slots=True)
class ViewRun:
    """What :func:`view_recording` logged: the replay's result and counts per entity."""

    result: ReplayResult
    counts: dict[str, int]
    recording_id: str


def view_recording(paths: Sequence[str | os.PathLike[str]], stream: rr.RecordingStream,
                   config: ReplayConfig | None = None, *, source: KBSource | None = None,
                   tick: Any = None, perceive: bool = True, timings: bool = True
                   ) -> ViewRun:
    """Log the recording's sensors, the replay's stages and outputs to ``stream``;
    ``perceive`` also runs perception (when the KB comes from elsewhere) to show it;
    ``timings`` ``False`` leaves out the per-stage timings (the only logged values that
    differ between runs)."""
    cfg = config or ReplayConfig()
    frames = FrameIndex()
    sensors = SensorLogger(stream, frames, timings=timings)
    files = [Path(p) for p in paths]
    with open_recording(*files) as rec:
        sensors.log_recording(rec, tick)
        stream.send_blueprint(blueprint(sensors))
        sink = RerunSink(stream, frames, list(sensors.cameras.values()))
        if source is None:
            source = (ViewPerceptionSource(sensors, **dict(cfg.kb_source_options))
                      if cfg.kb_source == "perception"
                      else make_kb_source(cfg.kb_source, **dict(cfg.kb_source_options)))
        result = run_replay(rec, cfg, sinks=(sink,), source=source)
        if perceive and cfg.kb_source != "perception" and source.name != "perception":
            # the stages of perception on the frames the schedule picks, beside the KB
            # the replay used (its outputs are not logged twice)
            run_replay(rec, replace(cfg, kb_source="perception"),
                       source=ViewPerceptionSource(sensors))
    sink.close(None)
    counts = dict(sensors.counts)
    counts.update({k: v for k, v in sink.counts.items()})
    rid = stream.get_recording_id()
    return ViewRun(result, counts, rid)


def write_rrd(paths: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str],
              config: ReplayConfig | None = None, **kwargs: Any) -> ViewRun:
    """:func:`view_recording` into the ``.rrd`` file ``out`` (written whole or not at all:
    to a temporary file beside it, renamed on success)."""
    cfg = config or ReplayConfig()
    with _rrd_file(paths, out, cfg) as stream:
        run = view_recording(paths, stream, cfg, **kwargs)
    return run


@contextlib.contextmanager
def _rrd_file(paths: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str],
              cfg: ReplayConfig) -> Iterator[rr.RecordingStream]:
    """A stream saved to a temporary file beside ``out``, which becomes ``out`` only if the
    block succeeds."""
    from recorder.atomic import atomic_output

    stream = new_stream(recording_id([str(p) for p in paths], cfg.to_json_dict()))
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".rrd.part", dir=target.parent)
    os.close(fd)
    try:
        stream.save(tmp)
        yield stream
        stream.flush()
        stream.disconnect()
        with atomic_output(target) as f, open(tmp, "rb") as src:
            f.write(src.read())
    finally:
        Path(tmp).unlink(missing_ok=True)


LIVE_MODES = ("spawn", "serve", "connect")
"""How :func:`live_view` shows the log: a native viewer spawned (needs a display), the web
viewer served over HTTP with a gRPC server (a robot without a screen), or sent to a
running viewer at an address."""


def live_view(paths: Sequence[str | os.PathLike[str]], mode: str,
              config: ReplayConfig | None = None, *, address: str | None = None,
              web_port: int = 9090, grpc_port: int = 9876, **kwargs: Any
              ) -> tuple[ViewRun, str]:
    """:func:`view_recording` to a live viewer (``mode`` of :data:`LIVE_MODES`); returns
    the run and where it is shown (a URL, or the address)."""
    from replay.errors import ReplayError

    cfg = config or ReplayConfig()
    stream = new_stream(recording_id([str(p) for p in paths], cfg.to_json_dict()))
    if mode == "spawn":
        stream.spawn(port=grpc_port, connect=True)
        where = f"a native viewer (port {grpc_port})"
    elif mode == "connect":
        url = address or f"rerun+http://127.0.0.1:{grpc_port}/proxy"
        stream.connect_grpc(url)
        where = url
    elif mode == "serve":
        url = stream.serve_grpc(grpc_port=grpc_port)
        rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=url)
        where = f"http://127.0.0.1:{web_port} (gRPC {url})"
    else:
        raise ReplayError(f"unknown view mode {mode!r} (known: {', '.join(LIVE_MODES)})")
    run = view_recording(paths, stream, cfg, **kwargs)
    stream.flush()
    return run, where


@contextlib.contextmanager
def rerun_log(paths: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str],
              config: ReplayConfig | None = None, *, timings: bool = True
              ) -> Iterator[tuple[RerunSink, KBSource | None]]:
    """For ``kejia replay --rerun OUT.rrd``: the sensors are logged on entry, the block
    runs the replay with the yielded sink (and, for ``perception``, the yielded KB source,
    which logs its frames; ``None`` otherwise); ``out`` is written when the block succeeds
    (to a temporary file beside it, renamed)."""
    cfg = config or ReplayConfig()
    with _rrd_file(paths, out, cfg) as stream:
        sensors = SensorLogger(stream, FrameIndex(), timings=timings)
        files = [Path(p) for p in paths]
        with open_recording(*files) as rec:
            sensors.log_recording(rec)
        stream.send_blueprint(blueprint(sensors))
        sink = RerunSink(stream, sensors.frames, list(sensors.cameras.values()))
        source = (ViewPerceptionSource(sensors, **dict(cfg.kb_source_options))
                  if cfg.kb_source == "perception" else None)
        yield sink, source
