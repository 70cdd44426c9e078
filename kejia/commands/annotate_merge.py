"""``kejia annotate merge SRC... -o OUT``: several annotators' descriptions in one dataset.

Not a top-level command: the ``annotate`` group mounts it. A SRC is an annotation dataset
folder (every annotator's descriptions, the scenes' KBs inline) or a ``.jsonl`` /
``.parquet`` file; the merge rules are :func:`annotate.merge.merge_descriptions`'s.
"""

from __future__ import annotations

import argparse

NAME = "merge"
HELP = "merge annotators' description files (or dataset folders) into one dataset file"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from annotate.merge import CONFLICT_POLICIES

    parser.add_argument("sources", nargs="+", metavar="SRC",
                        help="annotation dataset folders or .jsonl/.parquet description files")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="the merged dataset: .jsonl/.ndjson or .parquet (written "
                             "atomically)")
    parser.add_argument("--on-conflict", choices=CONFLICT_POLICIES, default="error",
                        help="one id with two different descriptions: error, or keep the one "
                             "saved latest (default error)")
    parser.add_argument("--confirmed-only", action="store_true",
                        help="keep confirmed descriptions only (default: every status)")


def run(args: argparse.Namespace) -> int:
    import sys

    from annotate.dataset import dataset_kind, write_dataset
    from annotate.descriptions import load_descriptions
    from annotate.merge import merge_descriptions

    dataset_kind(args.output)  # a bad suffix fails before the work
    sources = [(str(src), load_descriptions([src])) for src in args.sources]
    result = merge_descriptions(sources, on_conflict=args.on_conflict,
                                confirmed_only=args.confirmed_only)
    n = write_dataset(args.output, result.examples)
    dropped = [f"{k} {v}" for k, v in (("duplicate", result.duplicates),
                                        ("replaced", result.replaced),
                                        ("not confirmed", result.filtered)) if v]
    print(f"wrote {n} description{'s' if n != 1 else ''} from {len(sources)} "
          f"source{'s' if len(sources) != 1 else ''} to {args.output}"
          + (f" (dropped: {', '.join(dropped)})" if dropped else ""), file=sys.stderr)
    return 0
