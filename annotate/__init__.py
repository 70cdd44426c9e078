"""WEG-style datasets: schema, scene extraction, annotation UI, parser training, evaluation.

The main verbs and records::

    from annotate import generate_examples, write_dataset, read_dataset, train_on_dataset

- the dataset (:mod:`annotate.dataset`): :class:`Example`, :func:`read_dataset`,
  :func:`write_dataset`; the KB of an example (:mod:`annotate.kb_lookup`):
  :class:`KBResolver`;
- the generator (:mod:`annotate.generate`): :func:`generate_examples`,
  :class:`GeneratorConfig`, the description :class:`Shape` and template :class:`Family`;
- training and evaluation (:mod:`annotate.evaluation`): :func:`train_on_dataset`,
  :func:`grounding_accuracy`, :class:`TrainingSummary`;
- annotation of recordings (``docs/annotation.md``): :func:`extract_scenes`
  (:mod:`annotate.extract`), :class:`AnnotationDataset`, :func:`confirmed_examples` and
  :func:`load_training_data` (:mod:`annotate.descriptions`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from annotate.errors import AnnotateError

if TYPE_CHECKING:
    from annotate.dataset import DatasetError, Example, read_dataset, write_dataset
    from annotate.descriptions import AnnotationDataset, confirmed_examples, load_training_data
    from annotate.evaluation import TrainingSummary, grounding_accuracy, train_on_dataset
    from annotate.extract import extract_scenes
    from annotate.generate import (
        GeneratorConfig,
        GeneratorError,
        Shape,
        generate_examples,
        generate_scene_examples,
    )
    from annotate.kb_lookup import KBResolver, externalise_kbs
    from annotate.phrasings import Family

# Public name -> the module that defines it (imported on first access, so that
# ``import annotate.errors`` stays cheap for the command line).
_LAZY: dict[str, str] = {
    "DatasetError": "annotate.dataset",
    "Example": "annotate.dataset",
    "read_dataset": "annotate.dataset",
    "write_dataset": "annotate.dataset",
    "AnnotationDataset": "annotate.descriptions",
    "confirmed_examples": "annotate.descriptions",
    "load_training_data": "annotate.descriptions",
    "extract_scenes": "annotate.extract",
    "TrainingSummary": "annotate.evaluation",
    "grounding_accuracy": "annotate.evaluation",
    "train_on_dataset": "annotate.evaluation",
    "GeneratorConfig": "annotate.generate",
    "GeneratorError": "annotate.generate",
    "generate_examples": "annotate.generate",
    "generate_scene_examples": "annotate.generate",
    "Shape": "annotate.generate",
    "Family": "annotate.phrasings",
    "KBResolver": "annotate.kb_lookup",
    "externalise_kbs": "annotate.kb_lookup",
}

__all__ = [
    "AnnotateError",
    "AnnotationDataset",
    "DatasetError",
    "Example",
    "Family",
    "GeneratorConfig",
    "GeneratorError",
    "KBResolver",
    "Shape",
    "TrainingSummary",
    "confirmed_examples",
    "externalise_kbs",
    "extract_scenes",
    "generate_examples",
    "generate_scene_examples",
    "grounding_accuracy",
    "load_training_data",
    "read_dataset",
    "train_on_dataset",
    "write_dataset",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'annotate' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
