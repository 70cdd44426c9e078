"""Descriptions of an annotation dataset: who said what about which scene, and its review.

A description is an :class:`~annotate.dataset.Example` of ``kejia.weg/2``: the sentence,
the annotator (``human:<name>``), the time it was saved, the logical form and grounding the
annotator settled on, the review ``status`` and the parser's proposal beside it. Each
annotator's descriptions are one JSON Lines file, ``DS/descriptions/<name>.jsonl``,
rewritten whole and atomically (:func:`recorder.atomic.atomic_output`) on every save, so
annotators never write the same file and a crash leaves the last saved state.

:class:`AnnotationDataset` is the folder: its scenes (:mod:`annotate.extract_table`),
their KBs, and the descriptions; :meth:`AnnotationDataset.save` is safe to call from
several threads at once (a lock per annotator). The evaluation reads the gold data with
:func:`confirmed_examples` (a folder, or a ``.jsonl``/``.parquet`` export).
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from annotate.dataset import DatasetError, Example, dumps_jsonl, read_dataset, read_jsonl
from annotate.dataset_v2 import Status
from annotate.extract_table import Scene, read_scenes
from pipeline.kb import KnowledgeBase
from recorder.atomic import atomic_output

__all__ = [
    "ANNOTATOR_PREFIX",
    "DESCRIPTIONS_DIR",
    "AnnotationDataset",
    "Progress",
    "TrainingData",
    "annotator_name",
    "confirmed_examples",
    "is_annotator_name",
    "load_descriptions",
    "load_training_data",
    "split_by_scene",
    "with_kbs",
]

DESCRIPTIONS_DIR = "descriptions"
ANNOTATOR_PREFIX = "human:"
MAX_DESCRIPTIONS_PER_ANNOTATOR = 100_000

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$")


def is_annotator_name(text: object) -> bool:
    """Letters, digits, ``_`` and ``-``, starting with a letter or digit, at most 32 long
    (the name is a file name: ``descriptions/<name>.jsonl``)."""
    return isinstance(text, str) and bool(_NAME.match(text))


def annotator_name(annotator: str) -> str:
    """``alice`` of ``human:alice`` (other annotators are returned as they are)."""
    return annotator.removeprefix(ANNOTATOR_PREFIX)


@dataclass(frozen=True, slots=True)
class Progress:
    """How far an annotator is: scenes with at least one reviewed (confirmed or
    rejected) description of theirs, of ``total``; ``next_scene`` the first scene in
    table order without one (``None``: all done)."""

    annotator: str
    done: int
    total: int
    descriptions: int
    next_scene: str | None


class AnnotationDataset:
    """An annotation dataset folder (``DS/``): scenes, images and descriptions."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder).resolve()
        self.scenes: tuple[Scene, ...] = tuple(read_scenes(self.folder))
        self._by_id = {s.id: s for s in self.scenes}
        self._locks: dict[str, threading.Lock] = {}
        self._locks_guard = threading.Lock()
        self._cache: dict[str, list[Example]] = {}

    # ------------------------------------------------------------------ scenes
    def scene(self, scene_id: str) -> Scene | None:
        return self._by_id.get(scene_id)

    def kb_table(self) -> dict[str, KnowledgeBase]:
        """Scene id -> the KB the annotators saw."""
        return {s.id: s.kb for s in self.scenes}

    # ------------------------------------------------------------------ descriptions
    def _lock(self, name: str) -> threading.Lock:
        with self._locks_guard:
            return self._locks.setdefault(name, threading.Lock())

    def path_of(self, name: str) -> Path:
        if not is_annotator_name(name):
            raise DatasetError(f"annotator name {name!r} must be 1 to 32 letters, digits, "
                               f"'_' or '-', starting with a letter or digit")
        return self.folder / DESCRIPTIONS_DIR / f"{name}.jsonl"

    def annotators(self) -> list[str]:
        """Names of the annotators with a descriptions file, sorted."""
        folder = self.folder / DESCRIPTIONS_DIR
        if not folder.is_dir():
            return []
        return sorted(p.stem for p in folder.glob("*.jsonl") if is_annotator_name(p.stem))

    def _load(self, name: str) -> list[Example]:
        if name not in self._cache:
            path = self.path_of(name)
            items = read_jsonl(path) if path.exists() else []
            for ex in items:
                if annotator_name(ex.annotator) != name:
                    raise DatasetError(f"{path}: description {ex.id!r} is by "
                                       f"{ex.annotator!r}, not {ANNOTATOR_PREFIX}{name}")
            self._cache[name] = items
        return self._cache[name]

    def descriptions(self, name: str | None = None) -> list[Example]:
        """The descriptions of annotator ``name``, or of every annotator (by name)."""
        names = [name] if name is not None else self.annotators()
        out: list[Example] = []
        for n in names:
            with self._lock(n):
                out.extend(self._load(n))
        return out

    def save(self, description: Example) -> Example:
        """Add or replace (same id) one description of its annotator; returns it with its
        id. A new description without an id gets ``<scene>.<name>.<n>``."""
        name = annotator_name(description.annotator)
        path = self.path_of(name)
        if description.scene_id not in self._by_id:
            raise DatasetError(f"scene {description.scene_id!r} is not in {self.folder}")
        kb = self._by_id[description.scene_id].kb
        with self._lock(name):
            items = list(self._load(name))
            if not description.id:
                used = {e.id for e in items}
                n = sum(1 for e in items if e.scene_id == description.scene_id) + 1
                while f"{description.scene_id}.{name}.{n}" in used:
                    n += 1
                description = replace(description, id=f"{description.scene_id}.{name}.{n}")
            description.validate(f"description {description.id!r}")
            from annotate.dataset import check_grounding_in_kb

            check_grounding_in_kb(description.grounding, kb, f"description {description.id!r}")
            index = next((i for i, e in enumerate(items) if e.id == description.id), None)
            if index is None:
                if len(items) >= MAX_DESCRIPTIONS_PER_ANNOTATOR:
                    raise DatasetError(f"annotator {name!r} has "
                                       f"{MAX_DESCRIPTIONS_PER_ANNOTATOR} descriptions, the "
                                       f"most one file holds")
                items.append(description)
            else:
                items[index] = description
            text = dumps_jsonl(items)
            with atomic_output(path) as out:
                out.write(text.encode("utf-8"))
            self._cache[name] = items
        return description

    def progress(self, name: str) -> Progress:
        """How far annotator ``name`` is (see :class:`Progress`)."""
        items = self.descriptions(name)
        reviewed = {e.scene_id for e in items if e.status is not Status.PROPOSED}
        nxt = next((s.id for s in self.scenes if s.id not in reviewed), None)
        return Progress(name, sum(1 for s in self.scenes if s.id in reviewed),
                        len(self.scenes), len(items), nxt)

    def examples(self, *, confirmed_only: bool = True, inline_kb: bool = True
                 ) -> list[Example]:
        """Every annotator's descriptions (confirmed ones only by default), with the
        scene's KB inline so that they stand alone as a dataset."""
        items = [e for e in self.descriptions() if e.confirmed or not confirmed_only]
        return with_kbs(items, self.kb_table()) if inline_kb else items


def with_kbs(examples: Iterable[Example], table: dict[str, KnowledgeBase]) -> list[Example]:
    """``examples`` with the KB of their scene inline where they have neither ``kb`` nor
    ``kb_ref`` (scenes missing from ``table`` are an error)."""
    out = []
    for ex in examples:
        if ex.kb is None and ex.kb_ref is None:
            if ex.scene_id not in table:
                raise DatasetError(f"description {ex.id!r}: scene {ex.scene_id!r} is not in "
                                   f"the dataset's scene table")
            ex = replace(ex, kb=table[ex.scene_id])
        out.append(ex)
    return out


def load_descriptions(sources: Sequence[str | Path]) -> list[Example]:
    """The descriptions of ``sources``: annotation dataset folders (all annotators, KBs
    inline) or ``.jsonl``/``.parquet`` files, in order; every status is kept."""
    out: list[Example] = []
    for src in sources:
        path = Path(src)
        if path.is_dir():
            out.extend(AnnotationDataset(path).examples(confirmed_only=False))
        else:
            out.extend(read_dataset(path))
    return out


def confirmed_examples(source: str | Path) -> list[Example]:
    """The gold examples of ``source``: the confirmed descriptions of an annotation
    dataset folder (KBs inline) or of a dataset file (version-1 examples count as
    confirmed). This is what training and evaluation use."""
    return [e for e in load_descriptions([source]) if e.confirmed]


@dataclass(frozen=True, slots=True, eq=False)
class TrainingData:
    """The confirmed examples of several sources, ids unique, and where their KBs are."""

    examples: tuple[Example, ...]
    _resolvers: dict[str, Any] = field(repr=False)

    def kb_of(self, example: Example) -> KnowledgeBase:
        """The KB of one of :attr:`examples` (inline, by ``kb_ref`` relative to its file,
        or a :class:`DatasetError` saying it has none); a ``kb_of`` for
        :func:`annotate.evaluation.train_on_dataset`."""
        if example.kb is not None:
            return example.kb
        resolver = self._resolvers.get(example.id)
        if resolver is None:
            raise DatasetError(f"example {example.id!r} is not one of the training data's")
        kb: KnowledgeBase = resolver(example)
        return kb

    def split_by_scene(self, test_fraction: float, seed: int = 0) -> TrainingData:
        """The same data with :func:`split_by_scene` applied to its examples."""
        return TrainingData(tuple(split_by_scene(self.examples, test_fraction, seed)),
                            self._resolvers)


def load_training_data(sources: Sequence[str | Path]) -> TrainingData:
    """The confirmed examples of every source (folders and dataset files, in order): a
    folder's with their scene's KB inline, a file's as they are (a ``kb_ref`` is read
    relative to its file, lazily). Where two sources use one id, the n-th source's
    (from 1) becomes ``<n>:<id>``."""
    from annotate.kb_lookup import KBResolver

    out: list[Example] = []
    resolvers: dict[str, Any] = {}
    for n, src in enumerate(sources, start=1):
        path = Path(src)
        resolver = KBResolver.for_dataset(path)
        for ex in confirmed_examples(path):
            if ex.id in resolvers:
                ex = replace(ex, id=f"{n}:{ex.id}")
            resolvers[ex.id] = resolver
            out.append(ex)
    return TrainingData(tuple(out), resolvers)


def split_by_scene(examples: Iterable[Example], test_fraction: float, seed: int = 0
                   ) -> list[Example]:
    """``examples`` with split ``test`` for about ``test_fraction`` of their scenes and
    ``train`` for the rest, where they have no split yet (a generated dataset keeps its
    own). A scene is in ``test`` when the SHA-256 of ``"<seed>:<scene id>"`` read as a
    fraction of 2**64 is below ``test_fraction``: stable whatever else is in the data, so
    all descriptions of a scene stay on one side and no scene is seen in both."""
    import hashlib

    if not 0.0 <= test_fraction <= 1.0:
        raise DatasetError(f"the test fraction must be in [0, 1], got {test_fraction}")

    def side(scene_id: str) -> str:
        digest = hashlib.sha256(f"{seed}:{scene_id}".encode()).digest()
        return "test" if int.from_bytes(digest[:8], "big") / 2**64 < test_fraction else "train"

    return [ex if ex.split is not None else replace(ex, split=side(ex.scene_id))
            for ex in examples]
