"""``kejia annotate train DATASET -o MODEL``: learn a parser model from a WEG dataset.

Not a top-level command: the ``annotate`` group (:mod:`kejia.commands.annotate`) adds it.
Examples of split ``test`` (or of the families given with ``--test-family``) are held
out; the report gives exact-match accuracy (canonical LF equality) of the starting
parser and of the trained one on them, per template family, and the grounding accuracy
of the trained parser (predicted grounding equal to the gold one).
"""

from __future__ import annotations

import argparse
import contextlib

from kejia.commands._inputs import load_parser

NAME = "train"
HELP = "learn lexical entries and parse weights from a dataset; write one model file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", metavar="DATASET",
                        help="training data: .jsonl/.ndjson or .parquet (kejia.weg/1)")
    parser.add_argument("-o", "--output", required=True, metavar="MODEL",
                        help="where to write the model (kejia.parser/1 JSON)")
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
                             "(repeatable; adds to the dataset's own 'test' split)")
    parser.add_argument("--json", action="store_true",
                        help="print the report as JSON (see docs/language.md)")


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from annotate.dataset import Example as Record
    from annotate.dataset import KBResolver, read_dataset
    from annotate.errors import AnnotateError
    from pipeline.grounding import Grounder, GroundingError
    from pipeline.language.learn import Example, TrainConfig, evaluate, train
    from pipeline.language.parser import SemanticParser

    if args.epochs < 0:
        raise AnnotateError("--epochs must be >= 0")
    records = read_dataset(args.dataset)
    if not records:
        raise AnnotateError(f"{args.dataset}: the dataset holds no examples")
    held = set(args.test_family)
    train_recs = [r for r in records if r.split != "test" and r.family not in held]
    test_recs = [r for r in records if r.split == "test" or r.family in held]
    if not train_recs:
        raise AnnotateError(f"{args.dataset}: every example is held out; nothing to train on")

    def pairs(recs: list[Record]) -> list[Example]:
        return [Example.of(r.sentence, r.lf, r.family) for r in recs]

    base = load_parser(args.base)
    config = TrainConfig(epochs=args.epochs, seed=args.seed, genlex=not args.no_genlex)

    def progress(epoch: int, mistakes: int, n: int) -> None:
        print(f"epoch {epoch}: {mistakes}/{n} training examples mis-parsed", file=sys.stderr)

    report = train(pairs(train_recs), base, config, progress=progress)
    report.parser.save(args.output)

    resolver = KBResolver.for_dataset(args.dataset)
    grounders: dict[int, Grounder] = {}

    def grounding_accuracy(parser: SemanticParser, recs: list[Record]) -> float | None:
        if not recs:
            return None
        ok = 0
        for r in recs:
            try:
                kb = resolver(r)
            except AnnotateError:
                return None
            g = grounders.setdefault(id(kb), Grounder(kb))
            parses = parser.parse(r.sentence, k=1)
            with contextlib.suppress(GroundingError):
                ok += bool(parses) and sorted(g.ground(parses[0].lf)) == list(r.grounding)
        return ok / len(recs)

    test = pairs(test_recs)
    train_eval = evaluate(report.parser, pairs(train_recs))
    base_eval = evaluate(base, test) if test else None
    test_eval = evaluate(report.parser, test) if test else None
    ground_acc = grounding_accuracy(report.parser, test_recs)
    if args.json:
        out = {
            "dataset": str(args.dataset),
            "model": str(args.output),
            "train_examples": len(train_recs),
            "test_examples": len(test_recs),
            "induced_entries": list(report.induced),
            "epochs": [{"epoch": e, "mistakes": m, "n": n} for e, m, n in report.epochs],
            "train_exact_match": train_eval.to_json(),
            "test_exact_match_base": base_eval.to_json() if base_eval else None,
            "test_exact_match": test_eval.to_json() if test_eval else None,
            "test_grounding_accuracy": ground_acc,
        }
        print(json.dumps(out, indent=2))
        return 0
    print(f"trained on {len(train_recs)} examples, {len(report.induced)} entries induced; "
          f"model written to {args.output}")
    for line in report.induced:
        print(f"  + {line}")
    print(f"train exact match: {train_eval.correct}/{train_eval.n} = {train_eval.accuracy:.3f}")
    if base_eval is not None and test_eval is not None:
        print(f"held-out exact match: base {base_eval.accuracy:.3f} -> trained "
              f"{test_eval.correct}/{test_eval.n} = {test_eval.accuracy:.3f}")
        for fam, correct, n in test_eval.by_family:
            print(f"  {fam}: {correct}/{n}")
        if ground_acc is not None:
            print(f"held-out grounding accuracy: {ground_acc:.3f}")
    else:
        print("no held-out examples (no split 'test' and no --test-family)")
    return 0
