"""``kejia annotate curves DATASET...``: learning curves on an honest split (issue 14).

Not a top-level command: the ``annotate`` group (:mod:`kejia.commands.annotate`) adds it.
The confirmed examples of the datasets (:func:`annotate.descriptions.load_training_data`)
are split by scene, by logical form and by the held-out phrase families
(:func:`annotate.splits.make_split`, checked before use), then
:func:`annotate.curves.curves_on_dataset` trains from each starting lexicon at each size
and reports held-out exact match, grounding accuracy (all, and of the readings that are
not an exact match), Table 5's P/R, pair P/R and the perceptron's mistakes per epoch.
"""

from __future__ import annotations

import argparse
from typing import Any

NAME = "curves"
HELP = "learning curves: held-out accuracy after 10, 30, 100, ... training examples"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from annotate.phrasings import DEFAULT_HOLDOUT

    parser.add_argument("dataset", nargs="+", metavar="DATASET",
                        help="examples: .jsonl/.parquet files or annotation dataset folders "
                             "(confirmed examples only; their own splits are ignored)")
    parser.add_argument("--base", action="append", default=[], metavar="NAME",
                        help="starting lexicon: 'minimal' (pipeline/language/lexicon/"
                             "minimal.ccg), 'full' (the seed) or a .ccg/.json file; "
                             "repeatable (default: minimal and full)")
    parser.add_argument("--sizes", default="10,30,100,300,1000", metavar="N,N,...",
                        help="training sizes; sizes beyond the training part are left out "
                             "(default 10,30,100,300,1000)")
    parser.add_argument("--holdout", action="append", default=None, metavar="PATTERN",
                        help="tag pattern of a held-out phrase family (repeatable; default: "
                             f"{' '.join(DEFAULT_HOLDOUT)})")
    parser.add_argument("--test-fraction", type=float, default=0.3, metavar="F",
                        help="share of the scenes held out (default 0.3)")
    parser.add_argument("--max-test", type=int, default=0, metavar="N",
                        help="evaluate on a seeded sample of N held-out examples "
                             "(default 0: all)")
    parser.add_argument("--epochs", type=int, default=5, metavar="N",
                        help="perceptron epochs (default 5)")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the split and of the example order (default 0)")
    parser.add_argument("--split-out", metavar="DATASET",
                        help="also write the split examples there (.jsonl/.parquet) and "
                             "its manifest to DATASET.split.json (default: none)")
    parser.add_argument("--plot", metavar="PNG", help="also draw the curves (default: none)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args: argparse.Namespace) -> int:
    import json

    from annotate.curves import curves_on_dataset, minimal_parser
    from annotate.descriptions import load_training_data
    from annotate.errors import AnnotateError
    from annotate.phrasings import DEFAULT_HOLDOUT
    from kejia.commands._inputs import load_parser
    from pipeline.language import SemanticParser, TrainConfig

    try:
        sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    except ValueError as err:
        raise AnnotateError(f"--sizes must be integers separated by commas, got "
                            f"{args.sizes!r}") from err
    if not sizes or min(sizes) < 1 or args.epochs < 0:
        raise AnnotateError(f"--sizes must be >= 1 and --epochs >= 0, got {args.sizes!r} "
                            f"and {args.epochs}")
    names = args.base or ["minimal", "full"]
    bases = {n: (minimal_parser() if n == "minimal" else SemanticParser.default()
                 if n == "full" else load_parser(n)) for n in names}
    data = load_training_data(args.dataset)
    keep = None
    if args.split_out:
        from annotate.dataset import dataset_kind
        from annotate.splits import write_split

        dataset_kind(args.split_out)  # a bad suffix fails before the work
        out = args.split_out

        def keep(examples: list[Any], manifest: Any) -> None:
            write_split(out, examples, manifest)

    manifest, points = curves_on_dataset(
        data.examples, data.kb_of, bases, sizes,
        tuple(args.holdout or DEFAULT_HOLDOUT), args.test_fraction, args.seed,
        TrainConfig(epochs=args.epochs, seed=args.seed), args.max_test, keep_split=keep)
    if args.plot:
        from annotate.curves_plot import plot_curves

        plot_curves(points, args.plot)
    if args.json:
        print(json.dumps({"split": manifest.to_json_dict(),
                          "points": [p.to_json_dict() for p in points]}, indent=2))
        return 0
    print(f"split {manifest.name}: {manifest.train} train / {manifest.test} test examples, "
          f"{len(manifest.test_scenes)} test scenes; unseen families: "
          f"{', '.join(manifest.unseen) or 'none'}")
    for p in points:
        d = p.to_json_dict()
        print(f"{p.seed}: {p.size} examples: exact match {d['exact_match']}, grounding "
              f"{d['grounding_accuracy']} (not exact: {d['partial_grounding_accuracy']} of "
              f"{d['partial']}), pair P/R {d['pair_precision']}/{d['pair_recall']}, "
              f"mistakes per epoch {d['mistakes_per_epoch']}")
    return 0
