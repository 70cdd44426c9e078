"""``kejia annotate train DATASET... -o MODEL``: learn a parser model from WEG datasets.

Not a top-level command: the ``annotate`` group (:mod:`kejia.commands.annotate`) adds it.
A DATASET is a ``.jsonl``/``.parquet`` file (generated, merged or exported) or an
annotation dataset folder from ``kejia annotate extract`` (its annotators' descriptions
with the scenes' KBs); of every source only the confirmed examples are used (version-1
examples count as confirmed; :func:`annotate.descriptions.load_training_data`).
Examples of split ``test`` (or of the families given with ``--test-family``) are held
out; the training and the report (exact match and grounding accuracy) are
:func:`annotate.evaluation.train_on_dataset`'s. A progress bar shows on a terminal.
"""

from __future__ import annotations

import argparse

from kejia.commands._inputs import load_parser, save_parser

NAME = "train"
HELP = ("learn lexical entries and parse weights from datasets (files or annotated "
        "folders: confirmed examples); write one model file")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", nargs="+", metavar="DATASET",
                        help="training data: .jsonl/.ndjson or .parquet files (kejia.weg/1 "
                             "or /2) or annotation dataset folders; several are joined "
                             "(confirmed examples only)")
    parser.add_argument("-o", "--output", required=True, metavar="MODEL",
                        help="where to write the model (kejia.parser/1 JSON); an existing "
                             "file is replaced only when training succeeds")
    parser.add_argument("--base", metavar="FILE",
                        help="start from this model (.json) or lexicon (.ccg) instead of "
                             "the seed lexicon")
    parser.add_argument("--epochs", type=int, default=5, metavar="N",
                        help="perceptron epochs (default 5)")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the example order (default 0)")
    parser.add_argument("--no-genlex", action="store_true",
                        help="learn weights only, induce no lexical entries")
    parser.add_argument("--test-family", action="append", default=[], metavar="FAMILY",
                        help="hold out the examples of this template family as test data "
                             "(repeatable; adds to the dataset's own 'test' split; default: none)")
    parser.add_argument("--test-scenes", type=float, default=0.0, metavar="FRACTION",
                        help="hold out about this fraction of the scenes of examples without "
                             "a split (annotated ones) as test data, all descriptions of a "
                             "scene together, chosen by --seed (default 0: none)")
    parser.add_argument("--json", action="store_true",
                        help="print the report as JSON (see docs/language.md)")


def run(args: argparse.Namespace) -> int:
    import json

    from annotate.descriptions import load_training_data
    from annotate.errors import AnnotateError
    from annotate.evaluation import train_on_dataset
    from kejia.progress import progress
    from pipeline.language import TrainConfig

    if args.epochs < 0:
        raise AnnotateError(f"--epochs must be >= 0, got {args.epochs}")
    data = load_training_data(args.dataset)
    if args.test_scenes:
        data = data.split_by_scene(args.test_scenes, args.seed)
    source = ", ".join(map(str, args.dataset))
    base = load_parser(args.base)
    config = TrainConfig(epochs=args.epochs, seed=args.seed, genlex=not args.no_genlex)
    stages = config.epochs + (1 if config.genlex else 0)  # GENLEX reports as epoch 0
    with progress(stages, "training") as tick:
        parser, summary = train_on_dataset(
            data.examples, base, data.kb_of, config,
            test_families=args.test_family, progress=lambda _e, _m, _n: tick(1),
            source=source)
    save_parser(parser, args.output)
    if args.json:
        out = {"dataset": source if len(args.dataset) > 1 else str(args.dataset[0]),
               "model": str(args.output),
               **summary.to_json_dict()}
        print(json.dumps(out, indent=2, ensure_ascii=False))
        return 0
    train_eval, base_eval, test_eval = (summary.train_exact_match,
                                        summary.test_exact_match_base, summary.test_exact_match)
    print(f"trained on {_count(summary.train_examples, 'example')}, "
          f"{_count(len(summary.induced), 'entry', 'entries')} induced; "
          f"model written to {args.output}")
    for line in summary.induced:
        print(f"  + {line}")
    for epoch, mistakes, n in summary.epochs:
        print(f"epoch {epoch}: {mistakes}/{n} training examples mis-parsed")
    print(f"train exact match: {train_eval.correct}/{train_eval.n} = {train_eval.accuracy:.3f}")
    if base_eval is not None and test_eval is not None:
        print(f"held-out exact match: base {base_eval.accuracy:.3f} -> trained "
              f"{test_eval.correct}/{test_eval.n} = {test_eval.accuracy:.3f}")
        for fam, correct, n in test_eval.by_family:
            print(f"  {fam}: {correct}/{n}")
        if summary.test_grounding_accuracy is not None:
            print(f"held-out grounding accuracy: {summary.test_grounding_accuracy:.3f}")
    else:
        print("no held-out examples (no split 'test' and no --test-family)")
    return 0


def _count(n: int, one: str, many: str | None = None) -> str:
    return f"{n} {one if n == 1 else (many or one + 's')}"
