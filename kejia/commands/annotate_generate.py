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
                             "without .json); repeatable (default: none)")
    parser.add_argument("--per-object", type=int, default=3, metavar="N",
                        help="descriptions per object (default 3)")
    parser.add_argument("--paraphrases", type=int, default=2, metavar="N",
                        help="sentences per description (default 2)")
    from annotate.phrasings import DEFAULT_HOLDOUT

    parser.add_argument("--holdout", action="append", default=None, metavar="PATTERN",
                        help="tag pattern (fnmatch, e.g. 'family=relative-verb', "
                             "'frame=pass-me') whose examples get split 'test'; repeatable; "
                             f"default: {' '.join(DEFAULT_HOLDOUT)}")
    parser.add_argument("--no-split", action="store_true",
                        help="assign no split at all (overrides --holdout)")
    from annotate.generate import CONSTRUCT_FAMILIES

    parser.add_argument("--constructs", default="", metavar="FAMILIES",
                        help="also generate examples of the constructs beyond the paper: "
                             "'all' or a comma-separated list of "
                             f"{', '.join(str(f.value) for f in CONSTRUCT_FAMILIES)} "
                             "(default: none, the paper's "
                             "fragment only)")
    parser.add_argument("--per-construct", type=int, default=2, metavar="N",
                        help="examples of each construct per scene, with --constructs "
                             "(default 2)")
    parser.add_argument("--kb-dir", metavar="DIR",
                        help="write each scene's KB to DIR/<scene>.json and refer to it "
                             "(kb_ref) instead of inlining it in every example (default: "
                             "inline)")


def run(args: argparse.Namespace) -> int:
    import itertools
    import sys
    from collections import Counter
    from pathlib import Path

    from annotate.dataset import dataset_kind, write_dataset
    from annotate.errors import AnnotateError
    from annotate.generate import DEFAULT_HOLDOUT, GeneratorConfig, generate_scene_examples
    from annotate.kb_lookup import externalise_kbs
    from kejia.progress import progress
    from pipeline.kb import KnowledgeBase
    from replay.scenes import simulated_kbs

    if args.scenes < 0:
        raise AnnotateError(f"--scenes must be >= 0, got {args.scenes}")
    dataset_kind(args.output)  # fail on a bad suffix before the work
    holdout = None if args.no_split else tuple(args.holdout or DEFAULT_HOLDOUT)
    from annotate.generate import CONSTRUCT_FAMILIES

    known = {str(f.value): f for f in CONSTRUCT_FAMILIES}
    wanted = args.constructs.strip()
    names = list(known) if wanted == "all" else [c.strip() for c in wanted.split(",")
                                                  if c.strip()]
    unknown = [n for n in names if n not in known]
    if unknown:
        raise AnnotateError(f"--constructs: unknown construct {', '.join(map(repr, unknown))} "
                            f"(known: all, {', '.join(known)})")
    if args.per_construct < 1:
        raise AnnotateError(f"--per-construct must be >= 1, got {args.per_construct}")
    constructs = tuple(known[n] for n in names)
    config = GeneratorConfig(descriptions_per_object=args.per_object,
                             paraphrases=args.paraphrases, holdout=holdout,
                             constructs=constructs, per_construct=args.per_construct)
    given: list[tuple[str, KnowledgeBase]] = [(Path(p).stem, load_kb(p)) for p in args.kb]
    lo, hi = args.objects
    scenes = itertools.chain(given, simulated_kbs(args.scenes, args.seed, lo, hi))
    total = len(given) + args.scenes
    examples = []
    seen: dict[str, str] = {}
    with progress(total, "generating") as tick:
        for scene_id, kb in scenes:  # simulated scenes are made one at a time
            if scene_id in seen:
                raise AnnotateError(f"two scenes share the id {scene_id!r} ({seen[scene_id]} "
                                    f"and another); rename a --kb file")
            seen[scene_id] = "a --kb file" if len(seen) < len(given) else "a simulated scene"
            examples.extend(generate_scene_examples(kb, scene_id, args.seed, config))
            tick(1)
    out = Path(args.output)
    if args.kb_dir:
        examples = externalise_kbs(examples, args.kb_dir, base_dir=out.parent.resolve())
    n = write_dataset(out, examples)
    splits = Counter(e.split or "unassigned" for e in examples)
    summary = ", ".join(f"{k} {v}" for k, v in sorted(splits.items()))
    print(f"wrote {n} example{'s' if n != 1 else ''} from {total} "
          f"scene{'s' if total != 1 else ''} to {out} ({summary})", file=sys.stderr)
    return 0
