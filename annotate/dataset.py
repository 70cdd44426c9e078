"""The WEG-style dataset: one typed record per example, JSON Lines and Parquet.

An :class:`Example` is one annotated description of a scene: the sentence a user said,
its gold logical form (the ASCII syntax of :mod:`pipeline.language.lf_text`), the gold
grounding (the ids of the objects it denotes) and the knowledge base it is grounded in,
with who annotated it and the split / template-family metadata that training uses to
hold out whole phrasings.

JSON Lines (``.jsonl``) is the interchange form, one example a line; Parquet
(``.parquet``, through polars) is the working form. Both hold the same records and
convert losslessly. The format (``kejia.weg/1``) is documented in ``docs/dataset.md``.

The knowledge base of an example is either inline (``kb``: the ``kejia.kb/1`` JSON form)
or a reference (``kb_ref``: the path of a ``kejia.kb/1`` file, relative to the dataset
file), or neither, in which case it is looked up by ``scene_id`` in a KB table that the
caller provides. :class:`annotate.kb_lookup.KBResolver` implements these rules.

Every reader validates: a bad line raises :class:`DatasetError` naming the file, the
line (or row) and the field, and saying what was expected.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from annotate.errors import AnnotateError
from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase
from pipeline.language import UserAct, free_vars, parse_lf

__all__ = [
    "ACTS",
    "DATASET_FORMAT",
    "FIELDS",
    "DatasetError",
    "Example",
    "by_split",
    "check_examples",
    "check_grounding_in_kb",
    "dataset_kind",
    "dumps_jsonl",
    "from_frame",
    "is_label",
    "iter_jsonl_lines",
    "loads_jsonl",
    "read_dataset",
    "read_jsonl",
    "read_parquet",
    "to_frame",
    "write_dataset",
    "write_jsonl",
    "write_parquet",
]

DATASET_FORMAT = "kejia.weg/1"

#: The dialogue acts a sentence may carry (the values of :class:`~pipeline.language.UserAct`,
#: the parser's ``Parse.act``), as the ``act`` field writes them.
ACTS: tuple[str, ...] = tuple(a.value for a in UserAct)

#: Every field of the JSON form, in the order the writer emits them.
FIELDS = ("format", "id", "scene_id", "sentence", "lf", "grounding", "kb", "kb_ref",
          "annotator", "split", "family", "template", "act", "tags")

_LABEL = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.:=/+|-]*$")


def is_label(text: str) -> bool:
    """Whether ``text`` is a label (split, family, template, tag): letters, digits and
    ``_.:=/+|-``, starting with a letter or digit."""
    return bool(_LABEL.match(text))


class DatasetError(AnnotateError):
    """A dataset file or record is malformed; the message names the line and the field."""


@dataclass(frozen=True, slots=True)
class Example:
    """One annotated description of a scene.

    ``grounding`` is sorted and free of duplicates (the constructor does not sort:
    :meth:`create` and the readers do). At most one of ``kb`` (inline) and ``kb_ref``
    (a path relative to the dataset file) is set; with neither, the KB is found by
    ``scene_id`` in a KB table (see :class:`KBResolver`).

    ``family`` is the template (paraphrase) family the sentence was written from, the
    unit that training holds out to measure accuracy on unseen phrasings; ``template``
    identifies the exact template; ``tags`` are free labels (e.g. ``relation=left``,
    ``frame=bring-me``) for slicing evaluations.
    """

    id: str
    scene_id: str
    sentence: str
    lf: str
    grounding: tuple[int, ...]
    kb: KnowledgeBase | None = None
    kb_ref: str | None = None
    annotator: str = "unknown"
    split: str | None = None
    family: str | None = None
    template: str | None = None
    act: UserAct | None = None
    tags: tuple[str, ...] = field(default=())

    @classmethod
    def create(cls, *, id: str, scene_id: str, sentence: str, lf: str,
               grounding: Iterable[int], **rest: Any) -> Example:
        """Build and validate an example; ``grounding`` may be any iterable of ids and
        ``act`` a :class:`~pipeline.language.UserAct` or its string."""
        if isinstance(rest.get("act"), str):
            rest["act"] = _act(rest["act"], "example")
        ex = cls(id=id, scene_id=scene_id, sentence=sentence, lf=lf,
                 grounding=tuple(sorted({int(g) for g in grounding})), **rest)
        ex.validate()
        return ex

    # ------------------------------------------------------------------ validation
    def validate(self, where: str = "example") -> None:
        """Raise :class:`DatasetError` if a field is out of its documented range."""
        for name in ("id", "scene_id", "sentence", "lf", "annotator"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value.strip():
                raise DatasetError(f"{where}: field {name!r} must be a non-empty string, "
                                   f"got {value!r}")
        _check_lf(self.lf, where)
        if list(self.grounding) != sorted(set(self.grounding)) or not all(
                isinstance(g, int) and not isinstance(g, bool) for g in self.grounding):
            raise DatasetError(f"{where}: field 'grounding' must be sorted distinct integer "
                               f"object ids, got {list(self.grounding)!r}")
        if self.kb is not None and self.kb_ref is not None:
            raise DatasetError(f"{where}: fields 'kb' and 'kb_ref' are exclusive (give the "
                               f"KB inline or by reference, not both)")
        if self.kb_ref is not None and (not isinstance(self.kb_ref, str)
                                        or not self.kb_ref.strip()):
            raise DatasetError(f"{where}: field 'kb_ref' must be a non-empty path")
        if self.kb is not None:
            check_grounding_in_kb(self.grounding, self.kb, where)
        for name in ("split", "family", "template"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not _LABEL.match(value)):
                raise DatasetError(
                    f"{where}: field {name!r} must be a label of letters, digits and "
                    f"'_.:=/+|-' (e.g. 'train', 'relative.which'), got {value!r}")
        if self.act is not None and not isinstance(self.act, UserAct):
            raise DatasetError(f"{where}: field 'act' must be a UserAct (one of "
                               f"{list(ACTS)}), got {self.act!r}")
        if not all(isinstance(t, str) and _LABEL.match(t) for t in self.tags):
            raise DatasetError(f"{where}: field 'tags' must be a list of labels, "
                               f"got {list(self.tags)!r}")

    # ------------------------------------------------------------------ JSON form
    def to_json_dict(self) -> dict[str, Any]:
        """The documented JSON form; optional fields that are unset are left out."""
        out: dict[str, Any] = {
            "format": DATASET_FORMAT,
            "id": self.id,
            "scene_id": self.scene_id,
            "sentence": self.sentence,
            "lf": self.lf,
            "grounding": list(self.grounding),
        }
        if self.kb is not None:
            out["kb"] = self.kb.to_json_dict()
        if self.kb_ref is not None:
            out["kb_ref"] = self.kb_ref
        out["annotator"] = self.annotator
        for name in ("split", "family", "template"):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        if self.act is not None:
            out["act"] = self.act.value
        if self.tags:
            out["tags"] = list(self.tags)
        return out

    @classmethod
    def from_json_dict(cls, data: Any, where: str = "example",
                       kb_cache: dict[str, KnowledgeBase] | None = None) -> Example:
        """Parse and validate one record; ``where`` prefixes every error message."""
        if not isinstance(data, Mapping):
            raise DatasetError(f"{where}: expected a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(FIELDS))
        if unknown:
            raise DatasetError(f"{where}: unknown field(s) {unknown} (the fields of "
                               f"{DATASET_FORMAT} are {list(FIELDS)})")
        fmt = data.get("format", DATASET_FORMAT)
        if fmt != DATASET_FORMAT:
            raise DatasetError(f"{where}: field 'format': unsupported dataset format "
                               f"{fmt!r} (expected {DATASET_FORMAT!r})")
        for name in ("id", "scene_id", "sentence", "lf"):
            if name not in data:
                raise DatasetError(f"{where}: missing required field {name!r}")
        if "grounding" not in data:
            raise DatasetError(f"{where}: missing required field 'grounding' (the list of "
                               f"object ids the sentence denotes; [] for none)")
        ex_id = data["id"]
        if isinstance(ex_id, int) and not isinstance(ex_id, bool):
            ex_id = str(ex_id)
        strings = {name: data.get(name) for name in
                   ("scene_id", "sentence", "lf", "annotator", "kb_ref", "split", "family",
                    "template", "act")}
        for name, value in (("id", ex_id), *strings.items()):
            if value is not None and not isinstance(value, str):
                raise DatasetError(f"{where}: field {name!r} must be a string, got {value!r}")
        grounding = data["grounding"]
        if not isinstance(grounding, list) or not all(
                isinstance(g, int) and not isinstance(g, bool) for g in grounding):
            raise DatasetError(f"{where}: field 'grounding' must be a list of integer object "
                               f"ids, got {grounding!r}")
        if len(set(grounding)) != len(grounding):
            raise DatasetError(f"{where}: field 'grounding' repeats an object id: {grounding!r}")
        tags = data.get("tags", [])
        if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
            raise DatasetError(f"{where}: field 'tags' must be a list of strings, got {tags!r}")
        kb = _kb_from_field(data.get("kb"), where, kb_cache)
        ex = cls(id=ex_id, scene_id=strings["scene_id"] or "", sentence=strings["sentence"] or "",
                 lf=strings["lf"] or "", grounding=tuple(sorted(grounding)), kb=kb,
                 kb_ref=strings["kb_ref"], annotator=strings["annotator"] or "unknown",
                 split=strings["split"], family=strings["family"],
                 template=strings["template"],
                 act=_act(strings["act"], where) if strings["act"] is not None else None,
                 tags=tuple(tags))
        ex.validate(where)
        return ex


# ---------------------------------------------------------------------- helpers
def _act(text: str, where: str) -> UserAct:
    try:
        return UserAct(text)
    except ValueError as err:
        raise DatasetError(f"{where}: field 'act' must be one of {list(ACTS)}, "
                           f"got {text!r}") from err


def _check_lf(text: str, where: str) -> None:
    try:
        term = parse_lf(text)
    except PipelineError as err:
        raise DatasetError(f"{where}: field 'lf' is not a logical form: {err}") from err
    free = sorted(free_vars(term))
    if free:
        raise DatasetError(f"{where}: field 'lf' has free variable(s) {', '.join(free)}: bind "
                           f"them (exists y.) or quote object names (\"amsa\"), got {text!r}")


def check_grounding_in_kb(grounding: Sequence[int], kb: KnowledgeBase, where: str) -> None:
    """Raise :class:`DatasetError` if ``grounding`` names an object ``kb`` lacks."""
    missing = sorted(set(grounding) - set(kb.ids))
    if missing:
        raise DatasetError(f"{where}: field 'grounding' names object(s) {missing} that are "
                           f"not in the example's knowledge base (ids {list(kb.ids)})")


def _kb_from_field(value: Any, where: str,
                   cache: dict[str, KnowledgeBase] | None) -> KnowledgeBase | None:
    if value is None:
        return None
    if isinstance(value, str):  # the Parquet form stores the inline KB as JSON text
        key = value
    elif isinstance(value, Mapping):
        key = json.dumps(value, sort_keys=True)
    else:
        raise DatasetError(f"{where}: field 'kb' must be a {KnowledgeBase.__name__} JSON "
                           f"object (kejia.kb/1), got {type(value).__name__}")
    if cache is not None and key in cache:
        return cache[key]
    try:
        kb = KnowledgeBase.loads(value) if isinstance(value, str) else \
            KnowledgeBase.from_json_dict(value)
    except PipelineError as err:
        raise DatasetError(f"{where}: field 'kb': {err}") from err
    if cache is not None:
        cache[key] = kb
    return kb


def _kb_text(kb: KnowledgeBase) -> str:
    return json.dumps(kb.to_json_dict(), ensure_ascii=False, separators=(",", ":"))


def check_examples(examples: Iterable[Example], source: str = "dataset") -> list[Example]:
    """Validate ``examples`` as one dataset (distinct ids); return them as a list."""
    out = list(examples)
    seen: dict[str, int] = {}
    for i, ex in enumerate(out):
        if not isinstance(ex, Example):
            raise DatasetError(f"{source}: item {i} is a {type(ex).__name__}, not an Example")
        if ex.id in seen:
            raise DatasetError(f"{source}: example id {ex.id!r} is used twice (items "
                               f"{seen[ex.id]} and {i}); ids must be unique in a dataset")
        seen[ex.id] = i
    return out


def by_split(examples: Iterable[Example]) -> dict[str | None, list[Example]]:
    """Group examples by ``split`` (``None`` for unassigned), keeping their order."""
    groups: dict[str | None, list[Example]] = {}
    for ex in examples:
        groups.setdefault(ex.split, []).append(ex)
    return groups


# ---------------------------------------------------------------------- JSON Lines
def _atomic_write(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    """Write to a temporary file beside ``path`` (umask permissions), then rename it.

    Missing parent folders are created; a failure to write is a :class:`DatasetError`
    naming ``path`` and leaves an existing file as it was.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except OSError as err:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise DatasetError(f"{path}: cannot write the dataset: {err.strerror or err}") from err
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise


def iter_jsonl_lines(examples: Iterable[Example]) -> Iterator[str]:
    """The JSON Lines text of ``examples``, one line (with its newline) at a time."""
    for ex in examples:
        yield json.dumps(ex.to_json_dict(), ensure_ascii=False, separators=(", ", ": ")) + "\n"


def write_jsonl(path: str | Path, examples: Iterable[Example]) -> int:
    """Write ``examples`` one a line (UTF-8); returns how many. Atomic: all or nothing."""
    items = check_examples(examples, str(path))

    def write(fh: IO[bytes]) -> None:
        for line in iter_jsonl_lines(items):
            fh.write(line.encode("utf-8"))

    _atomic_write(Path(path), write)
    return len(items)


def dumps_jsonl(examples: Iterable[Example]) -> str:
    """The JSON Lines text of a dataset (distinct ids); :func:`loads_jsonl` reads it back."""
    return "".join(iter_jsonl_lines(check_examples(examples)))


def read_jsonl(path: str | Path) -> list[Example]:
    """Read and validate a JSON Lines dataset; blank lines are ignored."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise DatasetError(f"{path}: not UTF-8 text: {err}") from err
    except OSError as err:
        raise DatasetError(f"{path}: cannot read the dataset: {err.strerror or err}") from err
    return loads_jsonl(text, str(path))


def loads_jsonl(text: str, source: str = "<input>") -> list[Example]:
    """Parse JSON Lines ``text``; errors name ``source`` and the 1-based line number."""
    cache: dict[str, KnowledgeBase] = {}
    out: list[Example] = []
    # Only "\n" ends a line: JSON text may hold U+2028, U+0085 etc. unescaped.
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.removesuffix("\r")
        if not line.strip():
            continue
        where = f"{source}:{number}"
        try:
            data = json.loads(line)
        except json.JSONDecodeError as err:
            raise DatasetError(f"{where}: not valid JSON ({err.msg} at column {err.colno})") \
                from err
        out.append(Example.from_json_dict(data, where, cache))
    return check_examples(out, source)


# ---------------------------------------------------------------------- Parquet
def _schema() -> dict[str, Any]:
    import polars as pl

    return {
        "id": pl.String, "scene_id": pl.String, "sentence": pl.String, "lf": pl.String,
        "grounding": pl.List(pl.Int64), "kb": pl.String, "kb_ref": pl.String,
        "annotator": pl.String, "split": pl.String, "family": pl.String,
        "template": pl.String, "act": pl.String, "tags": pl.List(pl.String),
    }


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
    return pl.DataFrame(columns, schema=_schema())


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
        out.append(Example.from_json_dict(data, f"{source}: row {i}", cache))
    return check_examples(out, source)


def write_parquet(path: str | Path, examples: Iterable[Example]) -> int:
    """Write ``examples`` to Parquet (zstd); the file metadata carries the format."""
    frame = to_frame(examples)

    def write(fh: IO[bytes]) -> None:
        frame.write_parquet(fh, metadata={"format": DATASET_FORMAT})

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
    if fmt != DATASET_FORMAT:
        raise DatasetError(f"{path}: unsupported dataset format {fmt!r} "
                           f"(expected {DATASET_FORMAT!r})")
    return from_frame(frame, str(path))


# ---------------------------------------------------------------------- by suffix
_JSONL_SUFFIXES = (".jsonl", ".ndjson")
_PARQUET_SUFFIXES = (".parquet", ".pq")


def dataset_kind(path: str | Path) -> str:
    """``"jsonl"`` or ``"parquet"`` by the suffix of ``path``; :class:`DatasetError` otherwise."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in _JSONL_SUFFIXES:
        return "jsonl"
    if suffix in _PARQUET_SUFFIXES:
        return "parquet"
    raise DatasetError(f"{path}: unknown dataset file type {suffix or '(none)'!r}; use "
                       f"{' or '.join(_JSONL_SUFFIXES + _PARQUET_SUFFIXES)}")


def read_dataset(path: str | Path) -> list[Example]:
    """Read a ``.jsonl``/``.ndjson`` or ``.parquet``/``.pq`` dataset."""
    path = Path(path)
    return read_jsonl(path) if dataset_kind(path) == "jsonl" else read_parquet(path)


def write_dataset(path: str | Path, examples: Iterable[Example]) -> int:
    """Write a dataset in the form its suffix names; returns the number of examples."""
    path = Path(path)
    kind = dataset_kind(path)
    return write_jsonl(path, examples) if kind == "jsonl" else write_parquet(path, examples)
