"""``kejia annotate generate``: WEG-style examples from simulated scenes (or given KBs).

Not a top-level command: the ``annotate`` group (:mod:`kejia.commands.annotate`) adds it
as its ``generate`` sub-command with :func:`add_arguments` and :func:`run`.
"""

from __future__ import annotations

import argparse

from kejia.commands._inputs import load_kb

NAME = "generate"
HELP = "generate WEG-style examples (sentence, logical form, grounding) from simulated scenes"


def _range(text: str) -> tuple[int, int]:
    lo, sep, hi = text.partition(":")
    try:
        a = int(lo)
        b = int(hi) if sep else a
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"expected MIN:MAX or N, got {text!r}") from err
    if not 1 <= a <= b:
        raise argparse.ArgumentTypeError(f"need 1 <= MIN <= MAX, got {text!r}")
    return a, b


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-o", "--output", required=True, metavar="DATASET",
                        help="output dataset: .jsonl/.ndjson (JSON Lines) or .parquet")
    parser.add_argument("--scenes", type=int, default=20, metavar="N",
                        help="number of random simulated scenes (default 20)")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the scenes and of the sentences (default 0)")
    parser.add_argument("--objects", type=_range, default=(6, 12), metavar="MIN:MAX",
                        help="objects per simulated scene (default 6:12)")
    parser.add_argument("--kb", action="append", default=[], metavar="KB.json",
                        help="also describe this knowledge base (scene id: the file name "
                             "without .json); repeatable")
    parser.add_argument("--per-object", type=int, default=3, metavar="N",
                        help="descriptions per object (default 3)")
    parser.add_argument("--paraphrases", type=int, default=2, metavar="N",
                        help="sentences per description (default 2)")
    parser.add_argument("--holdout", action="append", default=None, metavar="PATTERN",
                        help="tag pattern (fnmatch, e.g. 'family=relative-verb', "
                             "'frame=pass-me') whose examples get split 'test'; repeatable; "
                             "default: the generator's DEFAULT_HOLDOUT")
    parser.add_argument("--no-split", action="store_true",
                        help="assign no split at all (overrides --holdout)")
    parser.add_argument("--kb-dir", metavar="DIR",
                        help="write each scene's KB to DIR/<scene>.json and refer to it "
                             "(kb_ref) instead of inlining it in every example")


def run(args: argparse.Namespace) -> int:
    import sys
    from collections import Counter
    from pathlib import Path

    from annotate.dataset import dataset_kind, externalise_kbs, write_dataset
    from annotate.errors import AnnotateError
    from annotate.generate import DEFAULT_HOLDOUT, GeneratorConfig, generate_examples
    from pipeline.errors import KBError
    from pipeline.kb import KnowledgeBase
    from replay.scenes import simulated_kbs

    if args.scenes < 0:
        raise AnnotateError("--scenes must be >= 0")
    dataset_kind(args.output)  # fail on a bad suffix before the work
    holdout = None if args.no_split else tuple(args.holdout or DEFAULT_HOLDOUT)
    config = GeneratorConfig(descriptions_per_object=args.per_object,
                             paraphrases=args.paraphrases, holdout=holdout)
    scenes: list[tuple[str, KnowledgeBase]] = []
    for path in map(Path, args.kb):
        try:
            scenes.append((path.stem, load_kb(path)))
        except KBError as err:
            raise KBError(f"{path}: {err}") from err
    lo, hi = args.objects
    scenes.extend(simulated_kbs(args.scenes, args.seed, lo, hi))
    ids = [s for s, _ in scenes]
    if len(set(ids)) != len(ids):
        raise AnnotateError(f"two scenes share an id: {sorted(i for i in ids if ids.count(i) > 1)}")
    examples = list(generate_examples(scenes, seed=args.seed, config=config))
    out = Path(args.output)
    if args.kb_dir:
        examples = externalise_kbs(examples, args.kb_dir, base_dir=out.parent.resolve())
    n = write_dataset(out, examples)
    splits = Counter(e.split or "unassigned" for e in examples)
    summary = ", ".join(f"{k} {v}" for k, v in sorted(splits.items()))
    print(f"wrote {n} examples from {len(scenes)} scenes to {out} ({summary})", file=sys.stderr)
    return 0
