"""The paper's Tables 4 and 5 from seeds: what ``kejia eval tables`` computes.

- **Table 4**, object recognition: leave-one-out cross-validation over the simulator's
  learning instances (:func:`annotate.perception_eval.loocv`, the ``kejia eval
  recognition`` path); spatial relations: one-relation logical forms over their (x, y)
  pairs, perceived against the ground truth on simulated scenes
  (:mod:`annotate.tables_relations`);
- **Table 5**, grounding P/R/F1 on held-out descriptions before and after training
  (:mod:`annotate.tables_grounding`), and the architecture test: simulated users, ASR
  noise, the dialogue manager, the planner and plan execution in the simulator
  (:mod:`annotate.architecture`), with the parser trained for the grounding table.

:func:`compute_tables` runs all four from one :class:`TablesConfig`; everything is seeded
and the result holds no timings, so :mod:`annotate.tables_render` writes the same bytes
on every run. :data:`PAPER` holds the paper's own figures, shown beside ours.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from annotate.architecture import (
    ArchitectureConfig,
    ArchitectureResult,
    run_architecture,
    run_user,
)
from annotate.errors import AnnotateError
from annotate.perception_eval import LoocvResult, learning_views, loocv
from annotate.tables_grounding import GroundingConfig, GroundingResult, evaluate_grounding
from annotate.tables_relations import RelationConfig, RelationResult, evaluate_relations

__all__ = ["PAPER", "RecognitionConfig", "TablesConfig", "TablesResult", "compute_tables"]

PAPER: Mapping[str, Any] = MappingProxyType({
    "recognition": (("RCO", 757, 31, 794, 0.96, 0.95, 0.95),
                    ("WEO", 570, 5, 597, 0.99, 0.95, 0.97)),
    "relations": (("WEG", 96, 2, 98, 0.98, 0.98, 0.98),),
    "grounding": (("WEG", 0.95, 0.81, 0.87),),
    "architecture": (("User 1", 10, 8, 23, 26), ("User 2", 10, 9, 26, 28),
                     ("User 3", 10, 8, 21, 25)),
})
"""The paper's Table 4 (name, TP, FP, total, P, R, F1), Table 5's grounding (name, P, R,
F1) and architecture rows (user, total groups, correct groups, correct queries, total
queries), as printed in Sect. 5."""


@dataclass(frozen=True, slots=True)
class RecognitionConfig:
    """LOOCV over ``instances_per_object`` learning views of each catalogue object (or of
    ``objects``, catalogue names) drawn from ``seed``."""

    instances_per_object: int = 32
    seed: int = 0
    objects: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.instances_per_object < 2:
            raise AnnotateError(f"recognition: leave-one-out needs at least 2 instances per "
                                f"object, got {self.instances_per_object}")


@dataclass(frozen=True, slots=True)
class TablesConfig:
    """The four parts' configurations (each part's defaults are the command's)."""

    recognition: RecognitionConfig = field(default_factory=RecognitionConfig)
    relations: RelationConfig = field(default_factory=RelationConfig)
    grounding: GroundingConfig = field(default_factory=GroundingConfig)
    architecture: ArchitectureConfig = field(default_factory=ArchitectureConfig)

    @classmethod
    def seeded(cls, seed: int, **parts: Any) -> TablesConfig:
        """The configuration with every part's seed set to ``seed``."""
        base = cls(**parts)
        return cls(replace(base.recognition, seed=seed), replace(base.relations, seed=seed),
                   replace(base.grounding, seed=seed), replace(base.architecture, seed=seed))

    def to_json_dict(self) -> dict[str, Any]:
        """The configuration as written beside the tables (``config.json``)."""
        arch = self.architecture
        r = self.recognition
        return {
            "recognition": {"instances_per_object": r.instances_per_object, "seed": r.seed,
                            "objects": list(r.objects) if r.objects is not None else None},
            "relations": _fields(self.relations),
            "grounding": {**_fields(self.grounding), "holdout": list(self.grounding.holdout),
                          "dataset": (list(self.grounding.dataset)
                                      if self.grounding.dataset is not None else None)},
            "architecture": {**{k: v for k, v in _fields(arch).items() if k != "users"},
                             "users": [{"name": u.name, "style": u.style,
                                        "word_error_rate": u.asr.word_error_rate,
                                        "confidence_mean": u.asr.confidence_mean}
                                       for u in arch.users]},
        }


def _fields(obj: Any) -> dict[str, Any]:
    return {name: getattr(obj, name) for name in obj.__dataclass_fields__}


@dataclass(frozen=True, slots=True)
class TablesResult:
    """Everything the tables show."""

    config: TablesConfig
    recognition: LoocvResult
    relations: RelationResult
    grounding: GroundingResult
    architecture: ArchitectureResult


Tick = Callable[[str, int], None]
"""Progress: ``tick(stage, n)`` after ``n`` units of ``stage`` (views, scenes, epochs,
dialogues)."""


def _recognition(rec: RecognitionConfig, tick: Callable[[int], None] | None = None
                 ) -> LoocvResult:
    from sim.learning import LearningParams

    views = learning_views(LearningParams(instances_per_object=rec.instances_per_object,
                                          seed=rec.seed),
                           list(rec.objects) if rec.objects is not None else None, tick)
    return loocv(views)


def _grounding(cfg: GroundingConfig) -> GroundingResult:
    return evaluate_grounding(cfg)


def compute_tables(config: TablesConfig | None = None, library: object = None,
                   tick: Tick | None = None, jobs: int = 1) -> TablesResult:
    """Tables 4 and 5 for ``config`` (see the module docstring). ``library`` is the object
    library perception uses (default: the shipped one).

    With ``jobs`` > 1 the independent parts run in that many worker processes: the
    leave-one-out, the relations and the grounding at once, then the users of the
    architecture test (each user's dialogues are seeded on their own, so the result is the
    same as with ``jobs`` 1). ``tick`` then reports the parts as they finish.
    """
    cfg = config or TablesConfig()
    if jobs < 1:
        raise AnnotateError(f"jobs must be at least 1, got {jobs}")

    def stage(name: str) -> Callable[[int], None] | None:
        return None if tick is None else (lambda n: tick(name, n))

    if jobs == 1:
        recognition = _recognition(cfg.recognition, stage("views"))
        relations = evaluate_relations(cfg.relations, library, stage("relation scenes"))
        grounding = _grounding(cfg.grounding)
        architecture = run_architecture(cfg.architecture, grounding.parser, library,
                                        stage("dialogues"))
        return TablesResult(cfg, recognition, relations, grounding, architecture)
    from concurrent.futures import ProcessPoolExecutor

    done = stage("parts")
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        rec_f = pool.submit(_recognition, cfg.recognition)
        rel_f = pool.submit(evaluate_relations, cfg.relations, library)
        grounding = pool.submit(_grounding, cfg.grounding).result()
        if done is not None:
            done(1)
        arch = cfg.architecture
        user_fs = [pool.submit(run_user, arch, u, grounding.parser, library)
                   for u in range(len(arch.users))]
        users = tuple(f.result() for f in user_fs)
        recognition, relations = rec_f.result(), rel_f.result()
    if done is not None:
        done(1)
    return TablesResult(cfg, recognition, relations, grounding,
                        ArchitectureResult(users, arch.kb_source))
