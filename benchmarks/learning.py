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
    ap.add_argument("--no-holdout", action="store_true",
                    help="split by scene and LF only (no held-out phrase family)")
    ap.add_argument("--max-test", type=int, default=0, metavar="N",
                    help="evaluate on a seeded sample of N held-out examples (0: all)")
    ap.add_argument("--domain", metavar="NAME",
                    help="a transfer domain (annotate/domains/NAME.yaml): its generated grid "
                         "scenes, trained from the minimal seed's function words and its nouns")
    ap.add_argument("--json", metavar="OUT")
    ap.add_argument("--plot", metavar="PNG")
    ap.add_argument("--ambiguity", action="store_true",
                    help="instead: attachment ambiguities of --scenes simulated scenes, the "
                         "first 70 %% of scenes training the weights from uniform ones")
    ap.add_argument("--plot-from", nargs="+", metavar="REPORT.json",
                    help="instead: draw --plot from the points of earlier --json reports")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.plot_from:
        return _replot(args.plot_from, args.plot)
    if args.ambiguity:
        return _ambiguity(args, t0)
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
    split, manifest = make_split(examples, seed_lex,
                                 held_out=() if args.no_holdout else DEFAULT_HOLDOUT,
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


def _replot(reports: list[str], png: str | None) -> int:
    from annotate.curves import CurvePoint, PointEvaluation
    from annotate.curves_plot import plot_curves

    if not png:
        raise SystemExit("--plot-from needs --plot PNG")
    points = []
    for path in reports:
        with open(path, encoding="utf-8") as fh:
            for d in json.load(fh)["points"]:
                n = d["n"]
                ev = PointEvaluation(n, round(d["exact_match"] * n), d["partial"], 0,
                                     round(d["grounding_accuracy"] * n), 0, 0, 0, 0, 0)
                points.append(CurvePoint(d["seed"], d["train_examples"], ev, (), 0))
    plot_curves(points, png)
    return 0


def _ambiguity(args: argparse.Namespace, t0: float) -> int:
    from annotate.ambiguity import (
        ambiguous_examples,
        attachment_accuracy,
        learn_attachment,
        uniform_parser,
    )
    from pipeline.language import SemanticParser
    from replay.scenes import simulated_kbs

    exs = ambiguous_examples(simulated_kbs(args.scenes, args.seed, 6, 12), args.seed)
    scenes = sorted({e.scene_id for e in exs})
    train_scenes = set(scenes[: round(0.7 * len(scenes))])
    train = [e for e in exs if e.scene_id in train_scenes]
    test = [e for e in exs if e.scene_id not in train_scenes]
    uniform = uniform_parser(SemanticParser.default())
    learned, epochs = learn_attachment(uniform, train, args.epochs, args.seed)
    report = {"train": len(train), "test": len(test),
              "uniform": attachment_accuracy(uniform, test).to_json_dict(),
              "learned": attachment_accuracy(learned, test).to_json_dict(),
              "hand_set_default": attachment_accuracy(SemanticParser.default(),
                                                      test).to_json_dict(),
              "mistakes_per_epoch": [m for _, m, _ in epochs],
              "attach_high_weight": learned.weight("attach:high")}
    for kind in ("pp", "rc"):
        part = [e for e in test if e.family == f"attach-{kind}"]
        report[f"learned_{kind}"] = attachment_accuracy(learned, part).to_json_dict()
        report[f"uniform_{kind}"] = attachment_accuracy(uniform, part).to_json_dict()
    text = json.dumps(report, indent=1)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
    print(text)
    print(f"total {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
