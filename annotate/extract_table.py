"""The scene table of an annotation dataset: one row per scene snapshot, images beside it.

An *annotation dataset* is a folder (``DS/``)::

    DS/scenes.parquet              the scene table (this module), format kejia.scenes/1
    DS/images/<scene>_1394.jpg     the 1394 camera's image of each scene (when recorded)
    DS/images/<scene>_kinect.jpg   the Kinect's colour image
    DS/descriptions/<name>.jsonl   each annotator's descriptions (kejia.weg/2)

A :class:`Scene` holds the snapshot's times, the KB the annotators describe (from the
replay's KB source), the ground-truth KB where the recording is simulated, and per image
the numbered object boxes drawn over it (:class:`ObjectBox`, in pixels). Image paths are
relative to the folder and checked to stay inside it. The columns are in
``docs/annotation.md``.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

from annotate.dataset import DatasetError
from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase
from recorder.atomic import atomic_output

__all__ = [
    "IMAGE_KINDS",
    "SCENES_FILE",
    "SCENES_FORMAT",
    "ObjectBox",
    "Scene",
    "SceneImage",
    "is_scene_id",
    "read_scenes",
    "write_scenes",
]

SCENES_FORMAT = "kejia.scenes/1"
SCENES_FILE = "scenes.parquet"
IMAGE_KINDS = ("1394", "kinect")
"""The images of a scene: the 1394 camera's (high resolution) and the Kinect's colour."""

_SCENE_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,127}$")


def is_scene_id(text: object) -> bool:
    """Letters, digits and ``_.-``, starting with a letter or digit, at most 128 long
    (a scene id is part of file names and URLs)."""
    return isinstance(text, str) and bool(_SCENE_ID.match(text)) and ".." not in text


@dataclass(frozen=True, slots=True)
class ObjectBox:
    """Where KB object ``id`` is in an image: pixels ``[x0, x1) x [y0, y1)``.

    ``source`` is ``mask`` (the tight box of the object's pixels, e.g. the simulator's
    instance mask) or ``projection`` (the KB's 3D box projected into the camera).
    """

    id: int
    x0: int
    y0: int
    x1: int
    y1: int
    source: str = "projection"

    def to_json_dict(self) -> dict[str, Any]:
        return {"id": self.id, "box": [self.x0, self.y0, self.x1, self.y1],
                "source": self.source}

    @classmethod
    def from_json_dict(cls, data: Any, where: str) -> ObjectBox:
        try:
            x0, y0, x1, y1 = (int(v) for v in data["box"])
            return cls(int(data["id"]), x0, y0, x1, y1, str(data.get("source", "projection")))
        except (KeyError, TypeError, ValueError) as err:
            raise DatasetError(f"{where}: an object box must be {{'id', 'box': [x0, y0, x1, "
                               f"y1], 'source'}}, got {data!r}") from err


@dataclass(frozen=True, slots=True)
class SceneImage:
    """One image of a scene: its ``kind`` (:data:`IMAGE_KINDS`), its path relative to the
    dataset folder, its size in pixels and the object boxes over it."""

    kind: str
    path: str
    width: int
    height: int
    boxes: tuple[ObjectBox, ...] = ()

    def to_json_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "path": self.path, "width": self.width,
                "height": self.height, "boxes": [b.to_json_dict() for b in self.boxes]}

    @classmethod
    def from_json_dict(cls, data: Any, where: str) -> SceneImage:
        try:
            kind, path = str(data["kind"]), str(data["path"])
            width, height = int(data["width"]), int(data["height"])
            boxes = tuple(ObjectBox.from_json_dict(b, where) for b in data.get("boxes", []))
        except (KeyError, TypeError, ValueError) as err:
            raise DatasetError(f"{where}: an image must be {{'kind', 'path', 'width', "
                               f"'height', 'boxes'}}, got {data!r}") from err
        if kind not in IMAGE_KINDS:
            raise DatasetError(f"{where}: image kind {kind!r} is not one of {list(IMAGE_KINDS)}")
        _check_relative(path, where)
        return cls(kind, path, width, height, boxes)


@dataclass(frozen=True, slots=True, eq=False)
class Scene:
    """One snapshot of a recording, as the annotators see it.

    ``log_ns`` / ``stamp_ns`` are the log and capture times of the Kinect frame;
    ``kb_source`` the replay KB source the ``kb`` came from (``perception`` or
    ``ground-truth``); ``ground_truth`` the simulator's KB of the same frame (``None``
    for real recordings).
    """

    id: str
    recording: str
    log_ns: int
    stamp_ns: int
    kb_source: str
    kb: KnowledgeBase
    ground_truth: KnowledgeBase | None
    images: tuple[SceneImage, ...]

    def image(self, kind: str) -> SceneImage | None:
        return next((i for i in self.images if i.kind == kind), None)


def _check_relative(path: str, where: str) -> None:
    p = PurePosixPath(path)
    if p.is_absolute() or ".." in p.parts or "\\" in path or not p.parts:
        raise DatasetError(f"{where}: image path {path!r} must be relative to the dataset "
                           f"folder and stay inside it")


def _kb_json(kb: KnowledgeBase) -> str:
    return json.dumps(kb.to_json_dict(), ensure_ascii=False, separators=(",", ":"))


def _load_kb(text: str, where: str) -> KnowledgeBase:
    try:
        return KnowledgeBase.loads(text)
    except PipelineError as err:
        raise DatasetError(f"{where}: {err}") from err


def write_scenes(folder: str | Path, scenes: Sequence[Scene],
                 metadata: dict[str, str] | None = None) -> Path:
    """Write ``folder/scenes.parquet`` (atomically); returns its path."""
    import polars as pl

    ids = [s.id for s in scenes]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise DatasetError(f"{folder}: scene id(s) {dup} are used twice")
    frame = pl.DataFrame({
        "scene_id": ids,
        "recording": [s.recording for s in scenes],
        "log_ns": [s.log_ns for s in scenes],
        "stamp_ns": [s.stamp_ns for s in scenes],
        "kb_source": [s.kb_source for s in scenes],
        "kb": [_kb_json(s.kb) for s in scenes],
        "ground_truth_kb": [_kb_json(s.ground_truth) if s.ground_truth is not None else None
                            for s in scenes],
        "images": [json.dumps([i.to_json_dict() for i in s.images], separators=(",", ":"))
                   for s in scenes],
    }, schema={"scene_id": pl.String, "recording": pl.String, "log_ns": pl.Int64,
               "stamp_ns": pl.Int64, "kb_source": pl.String, "kb": pl.String,
               "ground_truth_kb": pl.String, "images": pl.String})
    path = Path(folder) / SCENES_FILE
    with atomic_output(path) as out:
        frame.write_parquet(out, metadata={"format": SCENES_FORMAT, **(metadata or {})})
    return path


def read_scenes(folder: str | Path) -> list[Scene]:
    """The scenes of the dataset in ``folder``, in table order; :class:`DatasetError`
    naming the file and the row when it is not a valid scene table."""
    import polars as pl

    path = Path(folder) / SCENES_FILE
    try:
        meta = pl.read_parquet_metadata(path)
        frame = pl.read_parquet(path)
    except (OSError, FileNotFoundError) as err:
        raise DatasetError(f"{path}: cannot read the scene table: "
                           f"{getattr(err, 'strerror', None) or err} (make one with "
                           f"'kejia annotate extract')") from err
    except pl.exceptions.PolarsError as err:
        raise DatasetError(f"{path}: not a readable Parquet file: {err}") from err
    if meta.get("format") != SCENES_FORMAT:
        raise DatasetError(f"{path}: format {meta.get('format')!r} is not {SCENES_FORMAT!r}")
    return list(_rows(frame.iter_rows(named=True), str(path)))


def _rows(rows: Iterable[dict[str, Any]], source: str) -> Iterable[Scene]:
    seen: set[str] = set()
    for i, row in enumerate(rows):
        where = f"{source}: row {i}"
        sid = str(row.get("scene_id"))
        if not is_scene_id(row.get("scene_id")):
            raise DatasetError(f"{where}: scene id {sid!r} must be letters, digits and '_.-'")
        if sid in seen:
            raise DatasetError(f"{where}: scene id {sid!r} is used twice")
        seen.add(sid)
        try:
            images = json.loads(row["images"])
        except (TypeError, json.JSONDecodeError) as err:
            raise DatasetError(f"{where}: column 'images' is not JSON: {err}") from err
        gt = row.get("ground_truth_kb")
        yield Scene(id=sid, recording=str(row["recording"]), log_ns=int(row["log_ns"]),
                    stamp_ns=int(row["stamp_ns"]), kb_source=str(row["kb_source"]),
                    kb=_load_kb(row["kb"], f"{where}: column 'kb'"),
                    ground_truth=_load_kb(gt, f"{where}: column 'ground_truth_kb'")
                    if gt is not None else None,
                    images=tuple(SceneImage.from_json_dict(d, where) for d in images))
