"""The knowledge base of a dataset example: inline, by file reference, or by scene id.

:class:`KBResolver` finds it (the rules of ``docs/dataset.md``); :func:`externalise_kbs`
moves inline KBs to one file per scene and refers to them.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path

from annotate.dataset import DatasetError, Example, check_grounding_in_kb, is_label
from pipeline.errors import PipelineError
from pipeline.kb import KnowledgeBase

__all__ = ["KBResolver", "externalise_kbs"]


class KBResolver:
    """Finds the knowledge base of an example.

    An inline ``kb`` wins; a ``kb_ref`` is a path to a ``kejia.kb/1`` file, relative to
    ``base_dir`` (the dataset file's folder) unless absolute; otherwise ``scene_id`` is
    looked up in ``table``. Loaded files are cached in the resolver.
    """

    def __init__(self, base_dir: str | Path | None = None,
                 table: Mapping[str, KnowledgeBase] | None = None) -> None:
        self._base = Path(base_dir) if base_dir is not None else Path()
        self._table = dict(table or {})
        self._files: dict[Path, KnowledgeBase] = {}

    @classmethod
    def for_dataset(cls, dataset_path: str | Path,
                    table: Mapping[str, KnowledgeBase] | None = None) -> KBResolver:
        return cls(Path(dataset_path).parent, table)

    def __call__(self, example: Example) -> KnowledgeBase:
        if example.kb is not None:
            return example.kb
        if example.kb_ref is not None:
            path = Path(example.kb_ref)
            if not path.is_absolute():
                path = self._base / path
            kb = self._files.get(path)
            if kb is None:
                try:
                    kb = KnowledgeBase.loads(path.read_text(encoding="utf-8"))
                except OSError as err:
                    raise DatasetError(f"example {example.id!r}: field 'kb_ref': cannot "
                                       f"read {path}: {err.strerror or err}") from err
                except PipelineError as err:
                    raise DatasetError(f"example {example.id!r}: field 'kb_ref': "
                                       f"{path}: {err}") from err
                self._files[path] = kb
        else:
            try:
                kb = self._table[example.scene_id]
            except KeyError as err:
                raise DatasetError(
                    f"example {example.id!r} has neither 'kb' nor 'kb_ref' and its scene "
                    f"{example.scene_id!r} is not in the KB table (known scenes: "
                    f"{sorted(self._table)[:10]})") from err
        check_grounding_in_kb(example.grounding, kb, f"example {example.id!r}")
        return kb


def externalise_kbs(examples: Iterable[Example], directory: str | Path,
                    base_dir: str | Path) -> list[Example]:
    """Write each scene's inline KB to ``directory/<scene_id>.json`` and refer to it.

    Returns the examples with ``kb`` replaced by ``kb_ref`` (relative to ``base_dir``,
    the folder the dataset file will be written to). Scenes whose examples carry
    different inline KBs are an error.
    """
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise DatasetError(f"{directory}: cannot create the KB folder: "
                           f"{err.strerror or err}") from err
    written: dict[str, str] = {}
    out: list[Example] = []
    for ex in examples:
        if ex.kb is None:
            out.append(ex)
            continue
        if not is_label(ex.scene_id) or "/" in ex.scene_id:
            raise DatasetError(f"example {ex.id!r}: scene id {ex.scene_id!r} cannot be a "
                               f"file name")
        text = ex.kb.dumps()
        target = directory / f"{ex.scene_id}.json"
        if ex.scene_id in written:
            if written[ex.scene_id] != text:
                raise DatasetError(f"example {ex.id!r}: scene {ex.scene_id!r} has two "
                                   f"different inline knowledge bases")
        else:
            try:
                target.write_text(text, encoding="utf-8")
            except OSError as err:
                raise DatasetError(f"{target}: cannot write the KB: "
                                   f"{err.strerror or err}") from err
            written[ex.scene_id] = text
        ref = os.path.relpath(target, Path(base_dir))
        out.append(replace(ex, kb=None, kb_ref=Path(ref).as_posix()))
    return out
