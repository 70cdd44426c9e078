"""``kejia annotate agreement SRC...``: how far annotators agree on the same sentences.

Not a top-level command: the ``annotate`` group mounts it. For every pair of annotators:
Cohen's kappa on groundings and exact match on logical forms over the sentences of the
same scenes both annotated (:mod:`annotate.agreement`).
"""

from __future__ import annotations

import argparse

NAME = "agreement"
HELP = ("inter-annotator agreement: Cohen's kappa on groundings, exact match on logical "
        "forms, per pair of annotators")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sources", nargs="+", metavar="SRC",
                        help="annotation dataset folders or .jsonl/.parquet files with the "
                             "scenes' KBs inline (e.g. from 'kejia annotate merge')")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object per pair (default: a table)")


def run(args: argparse.Namespace) -> int:
    import json

    from annotate.agreement import pairwise_agreement
    from annotate.descriptions import load_descriptions
    from annotate.errors import AnnotateError

    examples = load_descriptions(args.sources)
    pairs = pairwise_agreement(examples)
    if not pairs:
        names = sorted({e.annotator for e in examples})
        raise AnnotateError(f"agreement needs two annotators; {', '.join(args.sources)} "
                            f"hold{'s' if len(args.sources) == 1 else ''} "
                            f"{len(names)}: {names}")
    if args.json:
        for p in pairs:
            print(json.dumps(p.to_json_dict(), ensure_ascii=False))
        return 0

    def num(x: float | None) -> str:
        return "-" if x is None else f"{x:.3f}"

    print(f"{'annotator a':<20} {'annotator b':<20} {'scenes':>6} {'items':>6} "
          f"{'kappa':>6} {'LF exact':>8}")
    for p in pairs:
        print(f"{p.a:<20} {p.b:<20} {p.scenes:>6} {p.items:>6} {num(p.kappa):>6} "
              f"{num(p.lf_exact):>8}")
    return 0
