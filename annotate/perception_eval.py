"""Evaluation of object recognition: leave-one-out cross-validation (the paper's Table 4).

The paper evaluates recognition by leave-one-out cross-validation (LOOCV) over its learning
instances (RCO: 25 objects, 794 instances; TP 757, FP 31, P 0.96, R 0.95, F1 0.95):
each instance in turn is recognised against a library learnt from all the *other*
instances, with their colour histograms as the shipped library has them (a weak match
that colour confirms names the instance, as in the pipeline; the instance's own view,
features and colour, is left out). ``TP`` counts instances recognised as their own
object, ``FP`` instances given another object's name, ``total`` all instances (an
unknown result is neither); ``P = TP / (TP + FP)``, ``R = TP / total``, ``F1`` their
harmonic mean.

:func:`loocv` does this on any labelled views (``sim.learning.learning_instances`` for the
simulated RCO set). Features are extracted once per instance; instance ``i`` is matched
against the library without view ``i`` (``recognize_features(..., exclude_view=i)``). The size
filter gets the object's true catalogue size as the "measured" size (a learning instance
has no point cloud), so it only ever removes wrong names.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from pipeline.perception.colour import colour_histogram
from pipeline.perception.features import FeatureConfig, Features, extract_features
from pipeline.perception.library import (
    LIBRARY_FEATURES,
    LabelledView,
    LibraryEntry,
    ObjectLibrary,
    sample_points,
    view_object_points,
)
from pipeline.perception.recognition import RecognitionConfig, recognize_features
from sim.learning import LearningInstance, LearningParams, learning_instances

__all__ = ["Counts", "LoocvResult", "format_counts_table", "learn_library", "learning_views",
           "loocv"]


@dataclass(frozen=True, slots=True)
class Counts:
    """``tp`` right names, ``fp`` wrong names, ``total`` things to name."""

    tp: int = 0
    fp: int = 0
    total: int = 0

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else 1.0

    @property
    def recall(self) -> float:
        return self.tp / self.total if self.total else 1.0

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0

    def __add__(self, other: Counts) -> Counts:
        return Counts(self.tp + other.tp, self.fp + other.fp, self.total + other.total)


@dataclass(frozen=True, slots=True)
class LoocvResult:
    """The overall counts, per-object counts, and the mistakes ``(true, given)`` (``given``
    None: left unknown), in instance order."""

    counts: Counts
    per_object: dict[str, Counts] = field(default_factory=dict)
    mistakes: tuple[tuple[str, str | None, str | None], ...] = ()


def learning_views(params: LearningParams | None = None, names: Sequence[str] | None = None,
                   tick: Callable[[int], None] | None = None) -> list[LearningInstance]:
    """The simulator's learning instances (``sim.learning``), all in memory."""
    out = []
    for inst in learning_instances(names, params):
        out.append(inst)
        if tick is not None:
            tick(1)
    return out


def learn_library(params: LearningParams | None = None, names: Sequence[str] | None = None,
                  features: FeatureConfig | None = None,
                  tick: Callable[[int], None] | None = None) -> ObjectLibrary:
    """The object library learnt from the simulator's learning instances (what
    ``kejia objects learn`` writes): ``params`` default to :class:`LearningParams`' (32
    views of each of the 25 catalogue objects), ``features`` to ``LIBRARY_FEATURES``."""

    def views() -> Iterator[LearningInstance]:
        for inst in learning_instances(names, params):
            yield inst
            if tick is not None:
                tick(1)

    return ObjectLibrary.build(views(), features or LIBRARY_FEATURES)


def loocv(views: Sequence[LabelledView], config: RecognitionConfig | None = None,
          tick: Callable[[int], None] | None = None) -> LoocvResult:
    """Leave-one-out cross-validation of recognition over ``views``."""
    cfg = config or RecognitionConfig()
    query_feats = [extract_features(v.image, v.mask, cfg.features) for v in views]
    colours = [colour_histogram(v.image, v.mask) for v in views]
    full = _library(views, query_feats, cfg.features, colours)
    per: dict[str, Counts] = {}
    mistakes = []
    total = Counts()
    for i, (v, f) in enumerate(zip(views, query_feats, strict=True)):
        rows, cols = np.flatnonzero(v.mask.any(axis=1)), np.flatnonzero(v.mask.any(axis=0))
        diag = float(np.hypot(rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1)) if len(rows) \
            else 0.0
        r = recognize_features(full, f, diag, tuple(v.size_m), cfg,  # type: ignore[arg-type]
                               exclude_view=i, camera=getattr(v, "camera", None),
                               colour=colours[i])
        c = Counts(int(r.name == v.name), int(r.name is not None and r.name != v.name), 1)
        per[v.name] = per.get(v.name, Counts()) + c
        total = total + c
        if r.name != v.name:
            mistakes.append((v.name, r.name, r.rejected))
        if tick is not None:
            tick(1)
    return LoocvResult(total, per, tuple(mistakes))


def _library(views: Sequence[LabelledView], feats: Sequence[Features],
             query: FeatureConfig, colours: Sequence[np.ndarray]) -> ObjectLibrary:
    """The library of all ``views``; its features are the strongest of the query's when the
    two extractions differ only in ``max_features`` (the same extraction, cut), with each
    view's colour histogram (as the shipped library has them)."""
    if replace(LIBRARY_FEATURES, max_features=0) != replace(query, max_features=0):
        return ObjectLibrary.build(views, LIBRARY_FEATURES)
    keep = LIBRARY_FEATURES.max_features or None
    return ObjectLibrary.from_features(
        (LibraryEntry(v.name, tuple(v.categories),
                      (float(v.size_m[0]), float(v.size_m[1]), float(v.size_m[2])), str(v.shape)),
         Features(f.points[:keep], f.responses[:keep], f.descriptors[:keep]),
         sample_points(view_object_points(v), f.points[:keep]), c)
        for v, f, c in zip(views, feats, colours, strict=True))


def format_counts_table(rows: Sequence[tuple[str, Counts]], title: str = "Object recognition"
                        ) -> str:
    """The paper's Table 4 layout: ``NAME TP FP Total P R F1``."""
    width = max([len(title), *(len(n) for n, _ in rows)])
    lines = [f"{title:<{width}}  {'TP':>5} {'FP':>5} {'Total':>6} {'P':>5} {'R':>5} {'F1':>5}"]
    for name, c in rows:
        lines.append(f"{name:<{width}}  {c.tp:>5} {c.fp:>5} {c.total:>6} {c.precision:>5.2f} "
                     f"{c.recall:>5.2f} {c.f1:>5.2f}")
    return "\n".join(lines)
