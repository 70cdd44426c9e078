"""The rerun sink of the replay: every output of the pipeline logged to a rerun recording.

:class:`RerunSink` is a :class:`replay.sinks.Sink` (registered as ``rerun`` in
:data:`replay.sinks.SINKS`): it logs each output on two timelines, ``mcap_log_time`` (the
recording's log time, a timestamp; never the wall clock) and ``frame`` (the index of the
latest Kinect frame at that log time, from :class:`FrameIndex`). The entity paths are the
constants of this module, documented in ``docs/viewing.md``:

- ``kb/graph`` (``GraphNodes``: one node per object, ``id name``) and
  ``kb/graph/<relation>`` (``GraphEdges``, directed: one entity per relation, so the edge
  set is labelled by its entity), ``kb/table`` (a markdown table), ``world/base_link/kb``
  (the KB's boxes, a colour per category);
- ``language/parse`` (the turn's logical form, derivation and score), ``language/log``,
  ``language/grounding`` (the referents), ``world/base_link/grounding`` (the referents'
  boxes, highlighted) and ``<camera image>/grounding`` (their image regions: the boxes
  projected through the camera's pinhole);
- ``dialogue/robot``, ``dialogue/state``;
- ``planning/plan`` and ``planning/steps`` (each step at its index on the ``plan_step``
  timeline), ``world/base_link/plan`` (the KB's boxes as each step leaves them);
- ``replay/log`` (what a stage skipped, and why).

Every call names its stream: no global rerun state.
"""

from __future__ import annotations

import bisect
import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from datetime import timedelta
from typing import Any

import numpy as np
import rerun as rr

from pipeline.kb import KnowledgeBase
from replay.outputs import (
    DialogueOutput,
    GroundingOutput,
    KBOutput,
    Output,
    ParseOutput,
    PlanOutput,
    RecordedTurn,
    SkipOutput,
)

__all__ = [
    "APPLICATION_ID",
    "ENTITY_PATHS",
    "FRAME_TIMELINE",
    "LOG_TIMELINE",
    "PLAN_LIFT_M",
    "PLAN_TIMELINE",
    "CameraView",
    "FrameIndex",
    "RerunSink",
    "category_color",
    "kb_boxes",
    "new_stream",
    "recording_id",
    "set_times",
]

APPLICATION_ID = "kejia"
LOG_TIMELINE = "mcap_log_time"
FRAME_TIMELINE = "frame"
PLAN_TIMELINE = "plan_step"
PLAN_LIFT_M = 0.15
"""How high a grasped object is drawn above where it stood (metres; ``sim.execute``'s
default lift)."""

ENTITY_PATHS = {
    "kb_graph": "kb/graph",
    "kb_table": "kb/table",
    "kb_boxes": "world/base_link/kb",
    "parse": "language/parse",
    "language_log": "language/log",
    "grounding": "language/grounding",
    "grounding_boxes": "world/base_link/grounding",
    "robot": "dialogue/robot",
    "state": "dialogue/state",
    "plan": "planning/plan",
    "steps": "planning/steps",
    "plan_boxes": "world/base_link/plan",
    "log": "replay/log",
}
"""Name -> entity path of what the sink logs (sensors and perception: :mod:`replay.rerun_view`)."""

_HIGHLIGHT = (255, 215, 0)


def recording_id(paths: Sequence[str], config: Any = None) -> str:
    """A recording id derived from the input alone: the BLAKE2b (128 bits; twice as fast as
    SHA-256 here) of the files' bytes and the configuration's JSON form, as a UUID-shaped
    hex text (equal inputs, equal ids)."""
    h = hashlib.blake2b(digest_size=16)
    for p in paths:
        with open(p, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    h.update(repr(config).encode())
    d = h.hexdigest()[:32]
    return f"{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:]}"


def new_stream(rid: str) -> rr.RecordingStream:
    """A recording stream with id ``rid`` that writes no wall-clock timeline (rerun's own
    ``log_time`` and ``log_tick`` are off; the caller sets ``mcap_log_time`` from the
    recording: ``rerun rrd compare`` ignores any timeline named ``log_time``) and no
    properties (they hold the wall-clock start)."""
    # chunks are cut by size only, never by the wall clock (the default flushes every 8 ms)
    batcher = rr.ChunkBatcherConfig(flush_tick=timedelta(days=1), flush_num_bytes=8 << 20,
                                    flush_num_rows=1 << 62)
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=rid, send_properties=False,
                                batcher_config=batcher)
    stream.set_log_time_enabled(False)
    stream.set_log_tick_enabled(False)
    return stream


def category_color(category: str) -> tuple[int, int, int]:
    """A stable colour per category (from its name's hash: the same in every run)."""
    d = hashlib.sha256(category.encode()).digest()
    return (64 + d[0] % 192, 64 + d[1] % 192, 64 + d[2] % 192)


@dataclass(slots=True)
class FrameIndex:
    """Log time -> index of the latest Kinect frame at or before it (0 before the first)."""

    times: list[int] = field(default_factory=list)

    def at(self, log_ns: int) -> int:
        return max(0, bisect.bisect_right(self.times, log_ns) - 1)


def set_times(stream: rr.RecordingStream, log_ns: int, frame: int) -> None:
    """Both timelines of one logged item (``log_time`` is the recording's log time)."""
    stream.set_time(LOG_TIMELINE, timestamp=np.datetime64(int(log_ns), "ns"))
    stream.set_time(FRAME_TIMELINE, sequence=int(frame))


@dataclass(frozen=True, slots=True)
class CameraView:
    """A camera's image entity, intrinsics and pose (``base_link`` <- optical), used to
    draw 3D boxes of ``base_link`` as image regions."""

    image_path: str
    k: np.ndarray
    width: int
    height: int
    camera_to_base: np.ndarray

    def project_box(self, center: Sequence[float], size: Sequence[float]
                    ) -> tuple[float, float, float, float] | None:
        """The image rectangle ``(x0, y0, x1, y1)`` around the box's corners (clipped), or
        ``None`` when the box is behind the camera or outside the image."""
        c, s = np.asarray(center, float), np.asarray(size, float) / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = c + corners * s
        base_to_cam = np.linalg.inv(self.camera_to_base)
        cam = pts @ base_to_cam[:3, :3].T + base_to_cam[:3, 3]
        if np.any(cam[:, 2] <= 0.05):
            return None
        uv = (cam / cam[:, 2:3]) @ self.k.T
        x0, y0 = np.clip(uv[:, :2].min(0), 0, (self.width, self.height))
        x1, y1 = np.clip(uv[:, :2].max(0), 0, (self.width, self.height))
        if x1 - x0 < 1 or y1 - y0 < 1:
            return None
        return float(x0), float(y0), float(x1), float(y1)


def kb_boxes(kb: KnowledgeBase, ids: Iterable[int] | None = None,
             moved: dict[int, tuple[float, float, float]] | None = None,
             color: tuple[int, int, int] | None = None) -> rr.Boxes3D:
    """The KB's objects (or those of ``ids``) with a position and size as 3D boxes in
    ``base_link``, labelled ``id name``, coloured by their first category; ``moved``
    replaces centres (the plan's playback)."""
    keep = None if ids is None else set(ids)
    centers, sizes, labels, colors = [], [], [], []
    for o in kb.objects:
        if o.position is None or o.size is None or (keep is not None and o.id not in keep):
            continue
        centers.append((moved or {}).get(o.id, o.position))
        sizes.append(o.size)
        labels.append(f"{o.id} {o.name}")
        colors.append(color or category_color(o.categories[0] if o.categories else ""))
    return rr.Boxes3D(centers=np.asarray(centers, np.float32).reshape(-1, 3),
                      sizes=np.asarray(sizes, np.float32).reshape(-1, 3), labels=labels,
                      colors=np.asarray(colors, np.uint8).reshape(-1, 3), show_labels=True)


def _kb_table(kb: KnowledgeBase) -> str:
    rows = ["| id | name | categories | position (m) | size (m) | relations |",
            "|---|---|---|---|---|---|"]
    for o in kb.objects:
        rels = []
        for rel, pairs in sorted(kb.relations.items(), key=lambda kv: str(kv[0])):
            rels += [f"{rel} {b}" for a, b in sorted(pairs) if a == o.id]
        pos = "" if o.position is None else ", ".join(f"{v:.3f}" for v in o.position)
        size = "" if o.size is None else ", ".join(f"{v:.3f}" for v in o.size)
        rows.append(f"| {o.id} | {o.name} | {', '.join(o.categories)} | {pos} | {size} | "
                    f"{'; '.join(rels)} |")
    return "\n".join(rows)


class RerunSink:
    """Logs the replay's outputs to ``stream`` (see the module docstring).

    ``frames`` maps log times to Kinect frame indices; ``cameras`` are the image entities
    on which grounded objects are outlined (filled in by the sensor logging).
    """

    def __init__(self, stream: rr.RecordingStream, frames: FrameIndex | None = None,
                 cameras: Sequence[CameraView] = ()) -> None:
        self.stream = stream
        self.frames = frames or FrameIndex()
        self.cameras = list(cameras)
        self.kb: KnowledgeBase | None = None
        self.counts: dict[str, int] = {}

    def _log(self, name: str, item: Any) -> None:
        path = ENTITY_PATHS.get(name, name)
        self.stream.log(path, item)
        self.counts[path] = self.counts.get(path, 0) + 1

    def write(self, output: Output) -> None:
        set_times(self.stream, output.log_ns, self.frames.at(output.log_ns))
        if isinstance(output, KBOutput):
            self._kb(output.kb)
        elif isinstance(output, ParseOutput):
            text = (f"**{output.utterance}**\n\nLF: `{output.lf_text}`\n\nact: {output.act}, "
                    f"score {output.score:.3f}\n\n```\n{output.derivation}\n```"
                    if output.ok else f"**{output.utterance}**\n\nno parse")
            self._log("parse", rr.TextDocument(text, media_type="text/markdown"))
            self._log("language_log", rr.TextLog(
                f"turn {output.turn}: {output.lf_text or 'no parse'}",
                level="INFO" if output.ok else "WARN"))
        elif isinstance(output, GroundingOutput):
            self._grounding(output)
        elif isinstance(output, DialogueOutput):
            self._log("robot", rr.TextLog(f"robot: {output.reply.text}", level="INFO"))
            state = output.reply.to_json_dict(output.kb)
            self._log("state", rr.TextDocument(
                "\n".join(f"- **{k}**: {v}" for k, v in state.items()),
                media_type="text/markdown"))
        elif isinstance(output, PlanOutput):
            self._plan(output)
        elif isinstance(output, SkipOutput):
            self._log("log", rr.TextLog(f"{output.stage}: {output.reason}", level="WARN"))
        elif isinstance(output, RecordedTurn):
            pass  # the recorded dialogue is logged with the sensors (dialogue/log)

    def _kb(self, kb: KnowledgeBase) -> None:
        self.kb = kb
        ids = [str(o.id) for o in kb.objects]
        colors = [category_color(o.categories[0] if o.categories else "") for o in kb.objects]
        self._log("kb_graph", rr.GraphNodes(
            ids, labels=[f"{o.id} {o.name}" for o in kb.objects],
            colors=np.asarray(colors, np.uint8).reshape(-1, 3), show_labels=True))
        for rel in sorted(kb.relations, key=str):
            pairs = sorted(kb.relations[rel])
            self._log(f"kb/graph/{rel}", rr.GraphEdges([(str(a), str(b)) for a, b in pairs],
                                                       graph_type="directed"))
        self._log("kb_table", rr.TextDocument(_kb_table(kb), media_type="text/markdown"))
        self._log("kb_boxes", kb_boxes(kb))

    def _grounding(self, g: GroundingOutput) -> None:
        kb = self.kb
        names = [kb.object(i).name if kb is not None and i in kb.ids else "?"
                 for i in g.object_ids]
        refs = ", ".join(f"{i} {n}" for i, n in zip(g.object_ids, names, strict=True))
        self._log("grounding", rr.TextLog(
            f"turn {g.turn}: {g.lf_text} -> {g.status} [{refs}]",
            level="INFO" if g.status == "unique" else "WARN"))
        if kb is None:
            return
        self._log("grounding_boxes", kb_boxes(kb, g.object_ids, color=_HIGHLIGHT))
        for cam in self.cameras:
            rects, labels = [], []
            for i in g.object_ids:
                o = kb.object(i)
                if o.position is None or o.size is None:
                    continue
                r = cam.project_box(o.position, o.size)
                if r is not None:
                    rects.append(r)
                    labels.append(f"{o.id} {o.name}")
            self._log(f"{cam.image_path}/grounding", rr.Boxes2D(
                array=np.asarray(rects, np.float32).reshape(-1, 4),
                array_format=rr.Box2DFormat.XYXY, labels=labels,
                colors=[_HIGHLIGHT] * len(rects)))

    def _plan(self, p: PlanOutput) -> None:
        if p.plan is None:
            self._log("plan", rr.TextDocument(f"turn {p.turn}, target {p.target}: no plan "
                                              f"({p.error})"))
            return
        steps = [str(s) for s in p.plan.steps]
        self._log("plan", rr.TextDocument(
            f"turn {p.turn}, target {p.target}, goal {p.goal.value}\n\n"
            + "\n".join(f"{i}. {s}" for i, s in enumerate(steps)),
            media_type="text/markdown"))
        kb = self.kb
        moved: dict[int, tuple[float, float, float]] = {}
        gone: set[int] = set()
        side = _staging_y(kb)
        for i, ((action, obj), text) in enumerate(zip(p.plan.actions, steps, strict=True)):
            self.stream.set_time(PLAN_TIMELINE, sequence=i)
            self._log("steps", rr.TextLog(f"{i}: {text}", level="INFO"))
            if kb is None or obj not in kb.ids:
                continue
            o = kb.object(obj)
            if o.position is None or o.size is None:
                continue
            x, y, z = moved.get(obj, o.position)
            if action == "grasp":
                moved[obj] = (x, y, z + PLAN_LIFT_M)
            elif action == "putdown":
                side += o.size[1] / 2
                moved[obj] = (x, side, o.position[2])
                side += o.size[1] / 2 + 0.03
            elif action == "give":
                gone.add(obj)
            keep = [j for j in kb.ids if j not in gone]
            self._log("plan_boxes", kb_boxes(kb, keep, moved))
        self.stream.reset_time()

    def close(self, context: Any) -> bytes:
        self.stream.flush()
        return b""


def _staging_y(kb: KnowledgeBase | None) -> float:
    """Where put-down objects are drawn: beside everything on the table (left, +y),
    as ``sim.execute`` stages them (3 cm gap)."""
    if kb is None:
        return 0.0
    ys = [o.position[1] + o.size[1] / 2 for o in kb.objects
          if o.position is not None and o.size is not None]
    return (max(ys) if ys else 0.0) + 0.03
