"""Scene snapshots from recordings: the images and KB the annotators describe.

:func:`extract_scenes` replays one or more recordings through the replay's synchroniser
(:class:`replay.sync.Synchroniser`) and keeps one Kinect frame every ``every_s`` seconds
of capture time (the first frame, then the first at least ``every_s`` after the last
kept). For each kept frame it writes the 1394 image (when recorded) and the Kinect colour
image as JPEG files, and makes a :class:`~annotate.extract_table.Scene`: the KB of the
replay's KB source (:mod:`replay.kbsource`: ``perception``, or ``ground-truth`` on a
simulated recording), the ground-truth KB where the recording is simulated, and the
numbered boxes of the KB's objects over each image.

Boxes are the KB's 3D boxes (``position``/``size`` in ``base_link``) projected into each
camera with the recorded calibration and transforms; on a simulated recording whose KB is
the ground truth, the Kinect image's boxes are the tight boxes of the simulator's instance
mask instead. Objects without geometry or outside an image get no box there.

The KB source ``auto`` (the default) is ``ground-truth`` when the recording has
``/sim/ground_truth`` (a simulated recording: the ground truth stands in for perception)
and ``perception`` otherwise.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from annotate.dataset import DatasetError
from annotate.errors import AnnotateError
from annotate.extract_table import ObjectBox, Scene, SceneImage, write_scenes
from pipeline.kb import KnowledgeBase
from recorder.atomic import atomic_output
from recorder.samples import GroundTruth
from recorder.topics import SIM_GROUND_TRUTH

__all__ = [
    "DEFAULT_EVERY_S",
    "DEFAULT_JPEG_QUALITY",
    "KB_SOURCE_CHOICES",
    "ExtractConfig",
    "ExtractError",
    "ExtractSummary",
    "extract_scenes",
    "parse_duration",
    "project_boxes",
]

DEFAULT_EVERY_S = 5.0
DEFAULT_JPEG_QUALITY = 90
KB_SOURCE_CHOICES = ("auto", "perception", "ground-truth")

_GT_TOLERANCE_NS = 50_000_000  # ground truth is stamped with its Kinect frame; 50 ms slack


class ExtractError(AnnotateError):
    """Scenes cannot be extracted (bad options, an unusable recording, an output folder)."""


_DURATION = re.compile(r"^\s*([0-9]*\.?[0-9]+)\s*(ms|s|min|m|h)?\s*$")
_UNIT_S = {"ms": 1e-3, "s": 1.0, None: 1.0, "m": 60.0, "min": 60.0, "h": 3600.0}


def parse_duration(text: str) -> float:
    """Seconds of ``text``: ``5s``, ``500ms``, ``2.5`` (seconds), ``1m``/``1min``, ``1h``."""
    m = _DURATION.match(text)
    if not m:
        raise ExtractError(f"duration {text!r} is not a number with an optional unit "
                           f"(ms, s, m, h), e.g. 5s")
    value = float(m.group(1)) * _UNIT_S[m.group(2)]
    if value <= 0:
        raise ExtractError(f"duration {text!r} must be positive")
    return value


@dataclass(frozen=True, slots=True)
class ExtractConfig:
    """``every_s``: seconds of capture time between snapshots (default 5);
    ``kb_source``: one of :data:`KB_SOURCE_CHOICES` (default ``auto``);
    ``jpeg_quality``: 1..100 (default 90); ``max_scenes``: stop after this many
    (``None``: no limit)."""

    every_s: float = DEFAULT_EVERY_S
    kb_source: str = "auto"
    jpeg_quality: int = DEFAULT_JPEG_QUALITY
    max_scenes: int | None = None

    def __post_init__(self) -> None:
        if not self.every_s > 0:
            raise ExtractError(f"every_s must be positive, got {self.every_s}")
        if self.kb_source not in KB_SOURCE_CHOICES:
            raise ExtractError(f"unknown KB source {self.kb_source!r} (known: "
                               f"{', '.join(KB_SOURCE_CHOICES)})")
        if not 1 <= self.jpeg_quality <= 100:
            raise ExtractError(f"jpeg_quality must be in 1..100, got {self.jpeg_quality}")
        if self.max_scenes is not None and self.max_scenes < 1:
            raise ExtractError(f"max_scenes must be at least 1, got {self.max_scenes}")


@dataclass(frozen=True, slots=True)
class ExtractSummary:
    """What :func:`extract_scenes` wrote: the scenes, the table's path, and per recording
    the KB source used."""

    scenes: tuple[Scene, ...]
    table: Path
    sources: tuple[tuple[str, str], ...]


def _check_output(folder: Path, overwrite: bool) -> None:
    if folder.exists() and not folder.is_dir():
        raise ExtractError(f"{folder} exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()) and not overwrite:
        raise ExtractError(f"{folder} is not empty (pass --overwrite to extract into it; "
                           f"its descriptions/ are kept)")


def extract_scenes(recordings: Sequence[str | Path], folder: str | Path,
                   config: ExtractConfig | None = None, *, overwrite: bool = False,
                   progress: Callable[[int], None] | None = None) -> ExtractSummary:
    """Extract scene snapshots of ``recordings`` into the dataset ``folder``.

    Refuses a non-empty ``folder`` unless ``overwrite``; every file is written atomically
    and the scene table last, so an interrupted extraction leaves no table that names
    missing images. ``progress`` is called with 1 per scene written.
    """
    config = config or ExtractConfig()
    folder = Path(folder)
    if not recordings:
        raise ExtractError("no recording given")
    stems = [Path(r).stem for r in recordings]
    if len(set(stems)) != len(stems):
        raise ExtractError(f"two recordings share a name ({stems}); scene ids are made from "
                           f"the names")
    _check_output(folder, overwrite)
    scenes: list[Scene] = []
    sources: list[tuple[str, str]] = []
    for path in recordings:
        left = None if config.max_scenes is None else config.max_scenes - len(scenes)
        if left == 0:
            break
        source_name, found = _extract_one(Path(path), folder, config, left, progress)
        scenes.extend(found)
        sources.append((str(path), source_name))
    if not scenes:
        raise ExtractError(f"no Kinect frame to snapshot in {', '.join(map(str, recordings))}")
    table = write_scenes(folder, scenes, {"every_s": repr(config.every_s),
                                          "kb_source": config.kb_source})
    _remove_stale_images(folder, scenes)
    return ExtractSummary(tuple(scenes), table, tuple(sources))


def _remove_stale_images(folder: Path, scenes: Sequence[Scene]) -> None:
    """After an extraction over an earlier one: the images no scene names any more."""
    used = {(folder / i.path).resolve() for s in scenes for i in s.images}
    images = folder / "images"
    for path in images.glob("*.jpg") if images.is_dir() else ():
        if path.resolve() not in used:
            path.unlink(missing_ok=True)


def _extract_one(path: Path, folder: Path, config: ExtractConfig, limit: int | None,
                 progress: Callable[[int], None] | None) -> tuple[str, list[Scene]]:
    from replay.errors import ReplayError
    from replay.reader import open_recording
    from replay.sync import SYNC_TOPICS, Synchroniser

    try:
        with open_recording(path) as rec:
            simulated = any(True for _ in rec.messages([SIM_GROUND_TRUTH]))
            name = config.kb_source
            if name == "auto":
                name = "ground-truth" if simulated else "perception"
            source = _make_source(name, simulated, path)
            sync = Synchroniser()
            truths: list[GroundTruth] = []
            out: list[Scene] = []
            last: int | None = None

            def handle(frames: Iterator[Any]) -> bool:
                nonlocal last
                for frame in frames:
                    if last is not None and frame.stamp_ns - last < config.every_s * 1e9:
                        continue
                    last = frame.stamp_ns
                    gt = _nearest(truths, frame.stamp_ns)
                    truths[:] = [t for t in truths if t.capture_ns >= frame.stamp_ns - 10**9]
                    out.append(_snapshot(path, len(out), frame, gt, name, source, folder,
                                         config))
                    if progress is not None:
                        progress(1)
                    if limit is not None and len(out) >= limit:
                        return True
                return False

            for msg in rec.messages(SYNC_TOPICS | {SIM_GROUND_TRUTH}):
                if msg.topic == SIM_GROUND_TRUTH and isinstance(msg.sample, GroundTruth):
                    truths.append(msg.sample)
                if handle(sync.feed(msg)):
                    return name, out
            handle(sync.finish())
            return name, out
    except (ReplayError, DatasetError) as err:
        raise ExtractError(f"{path}: {err}") from err


def _make_source(name: str, simulated: bool, path: Path) -> Any:
    from replay.kbsource import make_kb_source

    if name == "ground-truth" and not simulated:
        raise ExtractError(f"{path}: has no {SIM_GROUND_TRUTH} messages (ground truth exists "
                           f"only in simulated recordings: use --kb-source perception)")
    return make_kb_source(name)


def _nearest(truths: Sequence[GroundTruth], stamp_ns: int) -> GroundTruth | None:
    best = min(truths, key=lambda t: abs(t.capture_ns - stamp_ns), default=None)
    if best is None or abs(best.capture_ns - stamp_ns) > _GT_TOLERANCE_NS:
        return None
    return best


def _snapshot(path: Path, index: int, frame: Any, gt: GroundTruth | None, source_name: str,
              source: Any, folder: Path, config: ExtractConfig) -> Scene:
    from replay.groundtruth import kb_from_ground_truth
    from replay.kbsource import Observation

    scene_id = f"{path.stem}-{index:04d}"
    truth_kb = kb_from_ground_truth(gt) if gt is not None else None
    if source_name == "ground-truth":
        if truth_kb is None:
            raise ExtractError(f"{path}: no ground truth within {_GT_TOLERANCE_NS / 1e6:g} ms "
                               f"of the Kinect frame at {frame.stamp_ns} ns")
        kb = truth_kb
    else:
        kb = source.compute(Observation(frame.log_ns, frame.stamp_ns, frame))
    bundle = frame.bundle()
    images: list[SceneImage] = []
    if bundle.hires is not None and bundle.hires_camera is not None:
        boxes = project_boxes(kb, bundle.hires_camera, bundle.hires_to_base)
        images.append(_write_image(folder, scene_id, "1394", bundle.hires, boxes, config))
    kinect = project_boxes(kb, bundle.camera, bundle.camera_to_base)
    if source_name == "ground-truth" and gt is not None:
        kinect = _mask_boxes(gt.instance_mask, kb, kinect)
    images.append(_write_image(folder, scene_id, "kinect", bundle.rgb, kinect, config))
    return Scene(id=scene_id, recording=path.name, log_ns=frame.log_ns,
                 stamp_ns=frame.stamp_ns, kb_source=source_name, kb=kb,
                 ground_truth=truth_kb, images=tuple(images))


def project_boxes(kb: KnowledgeBase, camera: Any, pose: np.ndarray | None
                  ) -> tuple[ObjectBox, ...]:
    """The image boxes of the KB objects' 3D boxes seen by ``camera`` at ``pose``
    (camera -> ``base_link``); objects without geometry, behind the camera or outside
    the image get none."""
    from pipeline.perception.geometry import project

    if pose is None:
        return ()
    out = []
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)],
                     dtype=np.float64) * 0.5
    for obj in kb.objects:
        if obj.position is None or obj.size is None:
            continue
        corners = np.asarray(obj.position, np.float64) + signs * np.asarray(obj.size)
        u, v, z = project(corners, camera, pose)
        if not np.all(z > 0):
            continue
        x0, x1 = max(0, int(np.floor(u.min()))), min(camera.width, int(np.ceil(u.max())))
        y0, y1 = max(0, int(np.floor(v.min()))), min(camera.height, int(np.ceil(v.max())))
        if x1 > x0 and y1 > y0:
            out.append(ObjectBox(obj.id, x0, y0, x1, y1, "projection"))
    return tuple(out)


def _mask_boxes(mask: np.ndarray, kb: KnowledgeBase, fallback: Sequence[ObjectBox]
                ) -> tuple[ObjectBox, ...]:
    """Tight boxes of each KB object's pixels in an instance mask (ids as pixel values);
    an object with no pixel keeps its projected box."""
    by_id = {b.id: b for b in fallback}
    out = []
    for obj in kb.objects:
        ys, xs = np.nonzero(mask == obj.id)
        if len(xs):
            out.append(ObjectBox(obj.id, int(xs.min()), int(ys.min()), int(xs.max()) + 1,
                                 int(ys.max()) + 1, "mask"))
        elif obj.id in by_id:
            out.append(by_id[obj.id])
    return tuple(out)


def _write_image(folder: Path, scene_id: str, kind: str, rgb: np.ndarray,
                 boxes: tuple[ObjectBox, ...], config: ExtractConfig) -> SceneImage:
    import cv2

    ok, data = cv2.imencode(".jpg", np.ascontiguousarray(rgb[:, :, ::-1]),
                            [cv2.IMWRITE_JPEG_QUALITY, config.jpeg_quality])
    if not ok:
        raise ExtractError(f"cannot encode the {kind} image of scene {scene_id} as JPEG")
    rel = f"images/{scene_id}_{kind}.jpg"
    with atomic_output(folder / rel) as out:
        out.write(data.tobytes())
    height, width = rgb.shape[:2]
    return SceneImage(kind, rel, int(width), int(height), boxes)

