"""The Parquet form of a WEG dataset (polars): one row per example, one column per field.

:func:`to_frame` / :func:`from_frame` convert to and from a polars DataFrame;
:func:`write_parquet` / :func:`read_parquet` write and read files (zstd), the version in
the file's key-value metadata (``format``). A version-1 dataset has version 1's columns
only; version 2 adds ``status``, ``time``, ``proposal_lf`` and ``proposal_grounding``.
The schema is in ``docs/dataset.md``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

from annotate.dataset import (
    DATASET_FORMAT,
    DATASET_FORMATS,
    DatasetError,
    Example,
    _atomic_write,
    _kb_text,
    check_examples,
)
from annotate.dataset_v2 import FORMAT_V1, FORMAT_V2, has_v2_fields
from pipeline.kb import KnowledgeBase

__all__ = ["from_frame", "read_parquet", "to_frame", "write_parquet"]


def _schema(version: str = FORMAT_V2) -> dict[str, Any]:
    """The columns of ``version`` (version 2 adds the review columns at the end)."""
    import polars as pl

    columns: dict[str, Any] = {
        "id": pl.String, "scene_id": pl.String, "sentence": pl.String, "lf": pl.String,
        "grounding": pl.List(pl.Int64), "kb": pl.String, "kb_ref": pl.String,
        "annotator": pl.String, "split": pl.String, "family": pl.String,
        "template": pl.String, "act": pl.String, "tags": pl.List(pl.String),
    }
    if version == FORMAT_V2:
        columns.update({"status": pl.String, "time": pl.String, "proposal_lf": pl.String,
                        "proposal_grounding": pl.List(pl.Int64)})
    return columns


def _frame_format(examples: Sequence[Example]) -> str:
    return FORMAT_V2 if any(e.format == FORMAT_V2 for e in examples) else FORMAT_V1


def to_frame(examples: Iterable[Example]) -> Any:
    """A polars DataFrame, one row per example; ``kb`` holds the inline KB as JSON text."""
    import polars as pl

    items = check_examples(examples)
    kb_texts: dict[int, str] = {}

    def kb_text(kb: KnowledgeBase | None) -> str | None:
        if kb is None:
            return None
        key = id(kb)
        if key not in kb_texts:
            kb_texts[key] = _kb_text(kb)
        return kb_texts[key]

    columns: dict[str, list[Any]] = {
        "id": [e.id for e in items],
        "scene_id": [e.scene_id for e in items],
        "sentence": [e.sentence for e in items],
        "lf": [e.lf for e in items],
        "grounding": [list(e.grounding) for e in items],
        "kb": [kb_text(e.kb) for e in items],
        "kb_ref": [e.kb_ref for e in items],
        "annotator": [e.annotator for e in items],
        "split": [e.split for e in items],
        "family": [e.family for e in items],
        "template": [e.template for e in items],
        "act": [e.act.value if e.act is not None else None for e in items],
        "tags": [list(e.tags) for e in items],
    }
    version = _frame_format(items)
    if version == FORMAT_V2:  # version-1 datasets keep version 1's columns
        columns.update({
            "status": [e.status.value if e.status is not None else None for e in items],
            "time": [e.time for e in items],
            "proposal_lf": [e.proposal_lf for e in items],
            "proposal_grounding": [list(e.proposal_grounding)
                                   if e.proposal_grounding is not None else None
                                   for e in items],
        })
    return pl.DataFrame(columns, schema=_schema(version))


def from_frame(frame: Any, source: str = "<frame>") -> list[Example]:
    """Examples from a DataFrame of :func:`to_frame`'s schema; errors name the row."""
    expected = _schema()
    missing = [c for c in ("id", "scene_id", "sentence", "lf", "grounding")
               if c not in frame.columns]
    if missing:
        raise DatasetError(f"{source}: missing required column(s) {missing}")
    unknown = sorted(set(frame.columns) - set(expected))
    if unknown:
        raise DatasetError(f"{source}: unknown column(s) {unknown} (the columns of "
                           f"{DATASET_FORMAT} are {list(expected)})")
    cache: dict[str, KnowledgeBase] = {}
    out: list[Example] = []
    for i, row in enumerate(frame.iter_rows(named=True)):
        data = {k: v for k, v in row.items() if v is not None}
        if "tags" in data and not data["tags"]:
            del data["tags"]
        data["format"] = FORMAT_V2 if has_v2_fields(data) else FORMAT_V1
        out.append(Example.from_json_dict(data, f"{source}: row {i}", cache))
    return check_examples(out, source)


def write_parquet(path: str | Path, examples: Iterable[Example]) -> int:
    """Write ``examples`` to Parquet (zstd); the file metadata carries the format."""
    frame = to_frame(examples)
    version = FORMAT_V2 if "status" in frame.columns else FORMAT_V1

    def write(fh: IO[bytes]) -> None:
        frame.write_parquet(fh, metadata={"format": version})

    _atomic_write(Path(path), write)
    return int(frame.height)


def read_parquet(path: str | Path) -> list[Example]:
    """Read and validate a Parquet dataset written by :func:`write_parquet`."""
    import polars as pl

    path = Path(path)
    try:
        meta = pl.read_parquet_metadata(path)
        frame = pl.read_parquet(path)
    except OSError as err:
        raise DatasetError(f"{path}: cannot read the dataset: {err.strerror or err}") from err
    except pl.exceptions.PolarsError as err:
        raise DatasetError(f"{path}: not a readable Parquet file: {err}") from err
    fmt = meta.get("format", DATASET_FORMAT)
    if fmt not in DATASET_FORMATS:
        raise DatasetError(f"{path}: unsupported dataset format {fmt!r} "
                           f"(expected one of {list(DATASET_FORMATS)})")
    extra = sorted(set(frame.columns) - set(_schema(fmt)))
    if extra and fmt == FORMAT_V1:
        raise DatasetError(f"{path}: column(s) {extra} are of {FORMAT_V2}, but the file "
                           f"says {fmt}")
    return from_frame(frame, str(path))
