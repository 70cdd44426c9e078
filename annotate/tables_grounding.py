"""Table 5's grounding: precision, recall and F1 on held-out descriptions, before and after
training.

The paper reports grounding P 0.95, R 0.81, F1 0.87 on WEG, with the definitions of
Table 4: over the held-out descriptions, **TP** counts those whose grounding is exactly
the annotated one, **FP** those grounded to another set, **total** all of them;
P = TP / (TP + FP), R = TP / total. A description gets a grounding when the parser's best
reading of it is *complete* (no content word skipped: the dialogue manager never grounds
a partial reading) and groundable; one with no such reading counts against recall only,
which is the paper's "lower recall because of the sparse training data".

The data is a WEG-style dataset: the generator's descriptions
(:func:`annotate.generate.generate_examples`) of random simulated scenes' ground-truth
KBs (:func:`replay.scenes.simulated_kbs`), or any examples given (an annotated dataset).
The split is the dataset's: the ``test`` examples are held out (the generator's default
holds out whole phrasings, :data:`annotate.phrasings.DEFAULT_HOLDOUT`), the rest train
the parser (:func:`annotate.evaluation.train_on_dataset`). Exact match (canonical LF
equality) of the starting and of the trained parser is reported beside.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from annotate.dataset import Example
from annotate.errors import AnnotateError
from annotate.evaluation import TrainingSummary, held_out, train_on_dataset
from annotate.perception_eval import Counts
from annotate.phrasings import DEFAULT_HOLDOUT
from pipeline.errors import PipelineError
from pipeline.grounding import Grounder
from pipeline.kb import KnowledgeBase
from pipeline.language import SemanticParser, SentenceTooLongError, TrainConfig

__all__ = ["GroundingConfig", "GroundingResult", "dataset_examples", "evaluate_grounding",
           "generated_examples", "grounding_counts"]


@dataclass(frozen=True, slots=True)
class GroundingConfig:
    """The generated dataset (``scenes`` scenes of ``min_objects``..``max_objects``
    objects from ``seed``, ``descriptions_per_object`` and ``paraphrases`` as in
    ``kejia annotate generate``, the ``holdout`` tag patterns) and the training
    (``epochs``, ``genlex``, seeded by ``seed``). With ``dataset`` (``kejia.weg`` files
    or annotated scene folders) their confirmed examples are used instead of generated
    ones (see :func:`dataset_examples`)."""

    scenes: int = 20
    seed: int = 0
    min_objects: int = 6
    max_objects: int = 12
    descriptions_per_object: int = 3
    paraphrases: int = 2
    holdout: tuple[str, ...] = DEFAULT_HOLDOUT
    epochs: int = 5
    genlex: bool = True
    dataset: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.scenes < 1 or self.epochs < 0:
            raise AnnotateError(f"grounding: need scenes >= 1 and epochs >= 0, got "
                                f"{self.scenes} and {self.epochs}")


@dataclass(frozen=True, slots=True)
class GroundingResult:
    """Grounding counts of the starting parser (``base``) and of the trained one on the
    held-out examples, the training summary (exact match before and after), the trained
    parser, and where the examples came from."""

    base: Counts
    trained: Counts
    summary: TrainingSummary
    parser: SemanticParser
    source: str


def _kb_of(example: Example) -> KnowledgeBase:
    if example.kb is None:
        raise AnnotateError(f"example {example.id!r}: no knowledge base inline")
    return example.kb


def grounding_counts(parser: SemanticParser, examples: Sequence[Example],
                     kb_of: Callable[[Example], KnowledgeBase] = _kb_of) -> Counts:
    """TP, FP and total of ``parser`` on ``examples`` (see the module docstring)."""
    grounders: dict[int, Grounder] = {}
    tp = fp = 0
    for ex in examples:
        kb = kb_of(ex)
        grounder = grounders.setdefault(id(kb), Grounder(kb))
        try:
            parses = parser.with_names([o.name for o in kb.objects]).parse(ex.sentence, k=1)
        except SentenceTooLongError:
            continue
        if not parses or not parses[0].complete:
            continue
        try:
            ids = grounder.ground(parses[0].lf)
        except PipelineError:
            continue
        if sorted(ids) == list(ex.grounding):
            tp += 1
        else:
            fp += 1
    return Counts(tp, fp, len(examples))


def generated_examples(config: GroundingConfig) -> list[Example]:
    """The generated WEG-style dataset of ``config`` (KBs inline)."""
    from annotate.generate import GeneratorConfig, generate_examples
    from replay.scenes import simulated_kbs

    gen = GeneratorConfig(descriptions_per_object=config.descriptions_per_object,
                          paraphrases=config.paraphrases, holdout=config.holdout)
    scenes = simulated_kbs(config.scenes, config.seed, config.min_objects, config.max_objects)
    return list(generate_examples(scenes, config.seed, gen))


def dataset_examples(paths: Sequence[str]
                     ) -> tuple[list[Example], Callable[[Example], KnowledgeBase]]:
    """The confirmed examples of the datasets at ``paths`` (dataset files and extracted,
    annotated scene folders) and the lookup of their KBs:
    :func:`annotate.descriptions.load_training_data`, what ``kejia annotate train`` reads."""
    from annotate.descriptions import load_training_data

    data = load_training_data(list(paths))
    if not data.examples:
        raise AnnotateError(f"{', '.join(paths)}: no confirmed examples")
    return list(data.examples), data.kb_of


def evaluate_grounding(config: GroundingConfig | None = None,
                       base: SemanticParser | None = None,
                       examples: Sequence[Example] | None = None,
                       kb_of: Callable[[Example], KnowledgeBase] = _kb_of,
                       source: str | None = None,
                       progress: Callable[[int, int, int], None] | None = None
                       ) -> GroundingResult:
    """Train on the examples not held out and count grounding on the held-out ones.

    ``examples`` default to ``config.dataset``'s (:func:`dataset_examples`), else to
    :func:`generated_examples` of ``config``; ``base`` to the seed lexicon's parser.
    Raises :class:`AnnotateError` when nothing is held out.
    """
    cfg = config or GroundingConfig()
    start = base or SemanticParser.default()
    if examples is None and cfg.dataset is not None:
        examples, kb_of = dataset_examples(cfg.dataset)
        source = source or ", ".join(cfg.dataset)
    data = list(examples) if examples is not None else generated_examples(cfg)
    where = source or (f"generated: {cfg.scenes} simulated scene"
                       f"{'s' if cfg.scenes != 1 else ''}, seed {cfg.seed}")
    _, test = held_out(data)
    if not test:
        raise AnnotateError(f"{where}: no held-out (split 'test') examples to evaluate on")
    trained, summary = train_on_dataset(
        data, start, kb_of, TrainConfig(epochs=cfg.epochs, seed=cfg.seed, genlex=cfg.genlex),
        progress=progress, source=where)
    return GroundingResult(grounding_counts(start, test, kb_of),
                           grounding_counts(trained, test, kb_of), summary, trained, where)
