"""The WEG-style dataset: one typed record per example, JSON Lines and Parquet.

An :class:`Example` is one annotated description of a scene: the sentence a user said,
its gold logical form (the ASCII syntax of :mod:`pipeline.language.lf_text`), the gold
grounding (the ids of the objects it denotes) and the knowledge base it is grounded in,
with who annotated it and the split / template-family metadata that training uses to
hold out whole phrasings.

JSON Lines (``.jsonl``) is the interchange form, one example a line; Parquet
(``.parquet``, through polars) is the working form. Both hold the same records and
convert losslessly. The format (``kejia.weg/1``, and ``kejia.weg/2`` which adds the review
of a human annotation: :mod:`annotate.dataset_v2`) is documented in ``docs/dataset.md``.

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

from annotate.dataset_v2 import (
    FORMAT_V1,
    FORMAT_V2,
    FORMATS,
    V2_FIELDS,
    Status,
    check_time,
    has_v2_fields,
    parse_status,
)
from annotate.errors import AnnotateError
from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase
from pipeline.language import UserAct, free_vars, parse_lf

__all__ = [
    "ACTS",
    "DATASET_FORMAT",
    "DATASET_FORMATS",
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

DATASET_FORMAT = FORMAT_V1
"""The base version, written for records that use no field of a later one."""

DATASET_FORMATS = FORMATS
"""Every version a reader accepts (``kejia.weg/1``, ``kejia.weg/2``)."""

#: The dialogue acts a sentence may carry (the values of :class:`~pipeline.language.UserAct`,
#: the parser's ``Parse.act``), as the ``act`` field writes them.
ACTS: tuple[str, ...] = tuple(a.value for a in UserAct)

#: Every field of the JSON form, in the order the writer emits them.
FIELDS = ("format", "id", "scene_id", "sentence", "lf", "grounding", "kb", "kb_ref",
          "annotator", "split", "family", "template", "act", "tags", *V2_FIELDS)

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

    Version 2 (:mod:`annotate.dataset_v2`): ``status`` (``None``: a gold example, counted
    as confirmed), ``time`` (ISO 8601, given by whoever saved it), and the parser's
    proposal ``proposal_lf`` / ``proposal_grounding`` beside the annotator's answer. A
    rejected description may have an empty ``lf``.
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
    status: Status | None = None
    time: str | None = None
    proposal_lf: str | None = None
    proposal_grounding: tuple[int, ...] | None = None

    @property
    def confirmed(self) -> bool:
        """Whether the example is gold: confirmed by its annotator, or of version 1."""
        return self.status is None or self.status is Status.CONFIRMED

    @property
    def format(self) -> str:
        """The version its JSON form is written in (the lowest that holds it)."""
        return FORMAT_V2 if any(getattr(self, n) is not None for n in V2_FIELDS) else FORMAT_V1

    @classmethod
    def create(cls, *, id: str, scene_id: str, sentence: str, lf: str,
               grounding: Iterable[int], **rest: Any) -> Example:
        """Build and validate an example; ``grounding`` may be any iterable of ids and
        ``act`` a :class:`~pipeline.language.UserAct` or its string."""
        if isinstance(rest.get("act"), str):
            rest["act"] = _act(rest["act"], "example")
        if isinstance(rest.get("status"), str):
            rest["status"] = parse_status(rest["status"], "example", DatasetError)
        if rest.get("proposal_grounding") is not None:
            rest["proposal_grounding"] = tuple(sorted({int(g) for g in
                                                       rest["proposal_grounding"]}))
        ex = cls(id=id, scene_id=scene_id, sentence=sentence, lf=lf,
                 grounding=tuple(sorted({int(g) for g in grounding})), **rest)
        ex.validate()
        return ex

    # ------------------------------------------------------------------ validation
    def validate(self, where: str = "example") -> None:
        """Raise :class:`DatasetError` if a field is out of its documented range."""
        for name in ("id", "scene_id", "sentence", "lf", "annotator"):
            value = getattr(self, name)
            if name == "lf" and value == "" and self.status is Status.REJECTED:
                continue  # a rejected sentence need not have a reading
            if not isinstance(value, str) or not value.strip():
                raise DatasetError(f"{where}: field {name!r} must be a non-empty string, "
                                   f"got {value!r}")
        if self.lf or self.status is not Status.REJECTED:
            _check_lf(self.lf, where)
        _check_ids(self.grounding, "grounding", where)
        self._validate_v2(where)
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

    def _validate_v2(self, where: str) -> None:
        if self.status is not None and not isinstance(self.status, Status):
            raise DatasetError(f"{where}: field 'status' must be a Status, got {self.status!r}")
        if self.time is not None:
            check_time(self.time, where, DatasetError)
        if self.proposal_lf is not None:
            if not isinstance(self.proposal_lf, str) or not self.proposal_lf.strip():
                raise DatasetError(f"{where}: field 'proposal_lf' must be a non-empty string, "
                                   f"got {self.proposal_lf!r}")
            _check_lf(self.proposal_lf, where, "proposal_lf")
        if self.proposal_grounding is not None:
            _check_ids(self.proposal_grounding, "proposal_grounding", where)
            if self.kb is not None:
                check_grounding_in_kb(self.proposal_grounding, self.kb, where,
                                      "proposal_grounding")

    # ------------------------------------------------------------------ JSON form
    def to_json_dict(self) -> dict[str, Any]:
        """The documented JSON form; optional fields that are unset are left out."""
        out: dict[str, Any] = {
            "format": self.format,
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
        if self.status is not None:
            out["status"] = self.status.value
        for name in ("time", "proposal_lf"):
            if getattr(self, name) is not None:
                out[name] = getattr(self, name)
        if self.proposal_grounding is not None:
            out["proposal_grounding"] = list(self.proposal_grounding)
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
        if fmt not in DATASET_FORMATS:
            raise DatasetError(f"{where}: field 'format': unsupported dataset format "
                               f"{fmt!r} (expected one of {list(DATASET_FORMATS)})")
        if fmt == FORMAT_V1 and has_v2_fields(data):
            used = [n for n in V2_FIELDS if data.get(n) is not None]
            raise DatasetError(f"{where}: field(s) {used} are of {FORMAT_V2}, not {fmt}")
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
        v2 = _v2_from_json(data, where)
        ex = cls(id=ex_id, scene_id=strings["scene_id"] or "", sentence=strings["sentence"] or "",
                 lf=strings["lf"] or "", grounding=tuple(sorted(grounding)), kb=kb,
                 kb_ref=strings["kb_ref"], annotator=strings["annotator"] or "unknown",
                 split=strings["split"], family=strings["family"],
                 template=strings["template"],
                 act=_act(strings["act"], where) if strings["act"] is not None else None,
                 tags=tuple(tags), **v2)
        ex.validate(where)
        return ex


# ---------------------------------------------------------------------- helpers
def _act(text: str, where: str) -> UserAct:
    try:
        return UserAct(text)
    except ValueError as err:
        raise DatasetError(f"{where}: field 'act' must be one of {list(ACTS)}, "
                           f"got {text!r}") from err


def _v2_from_json(data: Mapping[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if data.get("status") is not None:
        out["status"] = parse_status(data["status"], where, DatasetError)
    for name in ("time", "proposal_lf"):
        value = data.get(name)
        if value is not None and not isinstance(value, str):
            raise DatasetError(f"{where}: field {name!r} must be a string, got {value!r}")
        if value is not None:
            out[name] = value
    ids = data.get("proposal_grounding")
    if ids is not None:
        if not isinstance(ids, list) or not all(
                isinstance(g, int) and not isinstance(g, bool) for g in ids) \
                or len(set(ids)) != len(ids):
            raise DatasetError(f"{where}: field 'proposal_grounding' must be a list of "
                               f"distinct integer object ids, got {ids!r}")
        out["proposal_grounding"] = tuple(sorted(ids))
    return out


def _check_ids(ids: Sequence[int], name: str, where: str) -> None:
    if list(ids) != sorted(set(ids)) or not all(
            isinstance(g, int) and not isinstance(g, bool) for g in ids):
        raise DatasetError(f"{where}: field {name!r} must be sorted distinct integer "
                           f"object ids, got {list(ids)!r}")


def _check_lf(text: str, where: str, name: str = "lf") -> None:
    try:
        term = parse_lf(text)
    except PipelineError as err:
        raise DatasetError(f"{where}: field {name!r} is not a logical form: {err}") from err
    free = sorted(free_vars(term))
    if free:
        raise DatasetError(f"{where}: field {name!r} has free variable(s) {', '.join(free)}: "
                           f"bind them (exists y.) or quote object names (\"amsa\"), "
                           f"got {text!r}")


def check_grounding_in_kb(grounding: Sequence[int], kb: KnowledgeBase, where: str,
                          name: str = "grounding") -> None:
    """Raise :class:`DatasetError` if ``grounding`` names an object ``kb`` lacks."""
    missing = sorted(set(grounding) - set(kb.ids))
    if missing:
        raise DatasetError(f"{where}: field {name!r} names object(s) {missing} that are "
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
# The Parquet form lives in annotate.dataset_parquet (polars is imported only there).
def to_frame(examples: Iterable[Example]) -> Any:
    """A polars DataFrame, one row per example (:func:`annotate.dataset_parquet.to_frame`)."""
    from annotate import dataset_parquet

    return dataset_parquet.to_frame(examples)


def from_frame(frame: Any, source: str = "<frame>") -> list[Example]:
    """Examples from a DataFrame of :func:`to_frame`'s schema; errors name the row."""
    from annotate import dataset_parquet

    return dataset_parquet.from_frame(frame, source)


def write_parquet(path: str | Path, examples: Iterable[Example]) -> int:
    """Write ``examples`` to Parquet (zstd); the file metadata carries the format."""
    from annotate import dataset_parquet

    return dataset_parquet.write_parquet(path, examples)


def read_parquet(path: str | Path) -> list[Example]:
    """Read and validate a Parquet dataset written by :func:`write_parquet`."""
    from annotate import dataset_parquet

    return dataset_parquet.read_parquet(path)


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
