"""Benchmark: learning curves from the minimal and the full seed (issue 14).

    .venv/bin/python benchmarks/learning.py [--scenes 40] [--sizes 10,30,100,300,1000]
        [--seeds minimal,full] [--json OUT.json] [--plot docs/learning_curve.png]

WEG-style examples of ``--scenes`` simulated scenes (``annotate.generate``), split by
scene and by phrase family (``annotate.splits.make_split``: test scenes are 30 %,
the generator's default held-out phrasings are test only, and no logical form is in
both parts), then ``annotate.curves.learning_curve``: exact match, grounding of the
partly right readings, Table 5's P/R and pair P/R on the held-out part, the perceptron's
mistakes per epoch and the entries induced, for every size and seed. The report holds
no timings but the total wall-clock time of the run (``time.perf_counter``), printed
last; the JSON and the plot are deterministic.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

# this folder holds a replay.py: the package of that name must win
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))


def main(argv: list[str] | None = None) -> int:
    from annotate.curves import (
        curve_examples,
        inline_kb,
        learning_curve,
        minimal_lexicon,
        minimal_parser,
    )
    from annotate.curves_plot import plot_curves
    from annotate.phrasings import DEFAULT_HOLDOUT
    from annotate.splits import make_split
    from pipeline.language import SemanticParser, TrainConfig

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sizes", default="10,30,100,300,1000")
    ap.add_argument("--seeds", default="minimal,full")
    ap.add_argument("--epochs", type=int, default=5)
    ap.add_argument("--max-test", type=int, default=0, metavar="N",
                    help="evaluate on a seeded sample of N held-out examples (0: all)")
    ap.add_argument("--domain", metavar="NAME",
                    help="a transfer domain (annotate/domains/NAME.yaml): its generated grid "
                         "scenes, trained from the minimal seed's function words and its nouns")
    ap.add_argument("--json", metavar="OUT")
    ap.add_argument("--plot", metavar="PNG")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    bases = {"minimal": minimal_parser(), "full": SemanticParser.default()}
    seed_lex = minimal_lexicon()
    if args.domain:
        from annotate.domains import domain_kbs, domain_lexicon, load_domain
        from annotate.generate import GeneratorConfig, generate_examples

        domain = load_domain(args.domain)
        seed_lex = domain_lexicon(domain, minimal_lexicon())
        examples = list(generate_examples(domain_kbs(domain, args.scenes, args.seed),
                                          args.seed, GeneratorConfig(holdout=None)))
        bases = {f"minimal+{args.domain}": SemanticParser(seed_lex)}
        args.seeds = ",".join(bases)
    else:
        examples = curve_examples(args.scenes, args.seed)
    split, manifest = make_split(examples, seed_lex, held_out=DEFAULT_HOLDOUT,
                                 seed=args.seed)
    train_part = [e for e in split if e.split == "train"]
    test_part = [e for e in split if e.split == "test"]
    bases = {k: bases[k] for k in args.seeds.split(",")}
    sizes = [int(s) for s in args.sizes.split(",")]
    if args.max_test and len(test_part) > args.max_test:
        import random

        test_part = random.Random(args.seed).sample(test_part, args.max_test)
    fams = Counter(e.family for e in test_part)
    points = []
    for name, base in bases.items():
        for size in sizes:  # one run at a time: the report is rewritten after each
            points += learning_curve(
                train_part, test_part, {name: base}, inline_kb, [size],
                TrainConfig(epochs=args.epochs, seed=args.seed),
                progress=lambda s, n: print(f"  {s} {n} ...", file=sys.stderr, flush=True))
            report = {"command": " ".join(["benchmarks/learning.py", *(argv or sys.argv[1:])]),
                      "split": manifest.to_json_dict(),
                      "test_families": dict(sorted(fams.items())),
                      "points": [p.to_json_dict() for p in points]}
            text = json.dumps(report, indent=1)
            if args.json:
                with open(args.json, "w", encoding="utf-8") as fh:
                    fh.write(text + "\n")
    if not args.json:
        print(text)
    for p in points:
        d = p.to_json_dict()
        print(f"{p.seed:8s} n={p.size:5d} exact {d['exact_match']} ground {d['grounding_accuracy']}"
              f" partial-ground {d['partial_grounding_accuracy']} (of {d['partial']})"
              f" mistakes {d['mistakes_per_epoch']} induced {p.induced}", file=sys.stderr)
    if args.plot:
        plot_curves(points, args.plot)
    print(f"total {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
