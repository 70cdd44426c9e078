"""Table 4's spatial relations: one-relation logical forms over their (x, y) pairs.

The paper: "we use the annotated logical forms containing only one relation, of the form
lambda x. exists y. c1(x) & r(x, y) & c2(y). Using these logical forms, we measure the
performance of r on the set of x, y pairs, then summarize these over all examples."

Here, for each of ``scenes`` random simulated scenes (``sim.random_scene``, scene ``k``
drawn from ``numpy.random.default_rng([seed, k])``), the simulated KeJia's first frame is
perceived (:func:`annotate.perception_scenes.perceive_scene`: perceived objects paired
with the scene's by mask IoU) and the WEG generator writes the one-relation descriptions
of the scene's ground-truth KB (shape ``one``). Each distinct logical form becomes the
pair query ``lambda x. lambda y. c1(x) & r(x, y) & c2(y)``, grounded
(:func:`pipeline.grounding.ground_relation`) in

- the ground-truth KB restricted to the objects visible in the frame (what perception can
  know), and
- the perceived KB, whose ids are mapped to the scene's through the pairing (an unpaired
  perceived object matches nothing);

TP counts the perceived pairs that the ground truth holds, FP the other perceived pairs,
total the ground truth's pairs; P = TP / (TP + FP), R = TP / total (as Table 4). The
counts are summed over all examples, overall and per relation ``r``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from annotate.errors import AnnotateError
from annotate.generate import GeneratorConfig, Shape, generate_scene_examples
from annotate.perception_eval import Counts
from annotate.phrasings import Family
from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase, Relation
from pipeline.language import And, Exists, Lambda, Pred, Term, parse_lf

__all__ = ["RelationConfig", "RelationResult", "evaluate_relations", "pair_query",
           "relation_counts"]


@dataclass(frozen=True, slots=True)
class RelationConfig:
    """``scenes`` scenes of ``min_objects``..``max_objects`` objects from ``seed``;
    ``descriptions_per_object`` one-relation descriptions tried per object (the
    generator's option; distinct logical forms are kept)."""

    scenes: int = 20
    seed: int = 0
    min_objects: int = 3
    max_objects: int = 15
    descriptions_per_object: int = 3

    def __post_init__(self) -> None:
        if self.scenes < 0 or self.seed < 0 or not 1 <= self.min_objects <= self.max_objects:
            raise AnnotateError(f"relations: need scenes >= 0, seed >= 0 and 1 <= min_objects "
                                f"<= max_objects, got {self.scenes}, {self.seed}, "
                                f"{self.min_objects} and {self.max_objects}")


@dataclass(frozen=True, slots=True)
class RelationResult:
    """The counts per relation (its ``*_rel`` predicate) and the number of scenes and of
    one-relation logical forms they rest on."""

    per_relation: Mapping[str, Counts] = field(default_factory=dict)
    scenes: int = 0
    examples: int = 0

    @property
    def total(self) -> Counts:
        out = Counts()
        for c in self.per_relation.values():
            out = out + c
        return out


def pair_query(lf: Term) -> tuple[Term, str] | None:
    """``lambda x. lambda y. c1(x) & r(x, y) & c2(y)`` and ``r`` for a one-relation
    ``lambda x. exists y. ...``; ``None`` for any other logical form."""
    if not isinstance(lf, Lambda) or not isinstance(lf.body, Exists):
        return None
    body = lf.body.body
    atoms = body.conjuncts if isinstance(body, And) else (body,)
    if not all(isinstance(a, Pred) for a in atoms):
        return None
    binary = [a for a in atoms if isinstance(a, Pred) and len(a.args) == 2]
    if len(binary) != 1 or isinstance(body, Exists):
        return None
    return Lambda(lf.var, Lambda(lf.body.var, body)), binary[0].name


def relation_counts(lfs: Iterable[str], truth: KnowledgeBase, perceived: KnowledgeBase,
                    to_truth: Mapping[int, int]) -> dict[str, Counts]:
    """The counts of each relation over the one-relation logical forms ``lfs`` (text
    form), ``perceived`` ids mapped by ``to_truth`` (see the module docstring)."""
    true_g, seen_g = Grounder(truth), Grounder(perceived)
    out: dict[str, Counts] = {}
    for text in lfs:
        query = pair_query(parse_lf(text))
        if query is None:
            continue
        term, rel = query
        gold = true_g.ground_relation(term)
        got = {(to_truth.get(a, -1 - a), to_truth.get(b, -1 - b))
               for a, b in seen_g.ground_relation(term)}
        tp = len(got & gold)
        out[rel] = out.get(rel, Counts()) + Counts(tp, len(got) - tp, len(gold))
    return out


def _visible_kb(kb: KnowledgeBase, visible: frozenset[int]) -> KnowledgeBase:
    objects = [o for o in kb.objects if o.id in visible]
    relations = {r: [(a, b) for a, b in kb.pairs(r) if a in visible and b in visible]
                 for r in Relation}
    return KnowledgeBase.create(objects, relations)


def evaluate_relations(config: RelationConfig | None = None, library: object = None,
                       tick: Callable[[int], None] | None = None) -> RelationResult:
    """The relation counts over ``config.scenes`` perceived scenes."""
    from annotate.perception_scenes import perceive_scene
    from replay.scenes import scene_kb
    from sim import random_scene

    cfg = config or RelationConfig()
    gen = GeneratorConfig(descriptions_per_object=cfg.descriptions_per_object, paraphrases=1,
                          shapes=MappingProxyType({Shape.ONE: 1.0}), unique_bias=0.0,
                          synonym_rate=0.0, families=(Family.REDUCED,), holdout=None)
    per: dict[str, Counts] = {}
    examples = 0
    for k in range(cfg.scenes):
        rng = np.random.default_rng([cfg.seed, k])
        n = int(rng.integers(cfg.min_objects, cfg.max_objects + 1))
        scene = random_scene(int(rng.integers(0, 2**31 - 1)), n,
                             name=f"relations-{cfg.seed}-{k:04d}")
        seen = perceive_scene(scene, library)
        truth = _visible_kb(scene_kb(scene), seen.visible)
        lfs = sorted({e.lf for e in generate_scene_examples(truth, scene.name, cfg.seed, gen)})
        examples += len(lfs)
        for rel, c in relation_counts(lfs, truth, seen.frame.kb, seen.to_gt).items():
            per[rel] = per.get(rel, Counts()) + c
        if tick is not None:
            tick(1)
    order = [r.predicate for r in Relation]
    ordered = {r: per[r] for r in sorted(per, key=lambda r: (order.index(r)
                                                             if r in order else len(order), r))}
    return RelationResult(ordered, cfg.scenes, examples)
