"""Benchmark: parse + grounding per query, grounding on large KBs, and nltk.ccg.

    .venv/bin/python benchmarks/language.py [--repeat 50] [--objects 1000] [--json]

1. The paper's sentences (Sect. 3-4, Table 3) and a few longer ones: median time of
   ``SemanticParser.parse`` + :func:`pipeline.grounding.Grounder.ground` per query on
   the Table 1 KB (goal: under 5 ms for the paper's sentences), with the chart's work
   counters.
2. nltk.ccg (application rules) on the same lexicon (the unary rules compiled into
   entries, ``tests/pipeline/language/nltk_bridge.py``), median time per sentence to all
   parses, against our parser asked for all parses too (wide beam, no skipping); the LF
   sets are checked to be equal.
3. Grounding alone on random KBs of ``--objects`` objects (seeded; rows of objects with
   the relations a table-top perception gives: left/right within a row, front/behind
   between rows, a few stacks), for one-, two- and three-variable queries, with the KB
   index built once (``Grounder``) and the one-off ``ground`` (index included).

4. Learning (``--learn``): WEG-style examples generated from ``--scenes`` simulated
   scenes (``annotate.generate``), split by the generator's held-out tags (whole
   template families such as ``relative-verb`` and phrasings such as
   ``rel=on-the-left-side-of`` are test only). Two settings:

   - *paraphrased*: the sentences rewritten with vocabulary the seed lacks
     ("beverage", "carton", "to the left hand side of", "at the rear of",
     "underneath of"), training from the seed lexicon;
   - *reduced seed*: the seed lexicon without most relation synonyms and request frames,
     training on the generator's own sentences.

   Exact-match accuracy (canonical LF equality) on the held-out examples before and after
   training, and the training time. A third setting, *constructs*: the generator's
   examples of negation, superlatives, between, gaps, counting, ... (issue 13 B; every
   third one held out), training from the seed without the entries of those
   constructs; with the paper's held-out examples (training on both, from the full
   seed) to check that they did not regress.

Section 1 also times the constructs of issue 13 B (``CONSTRUCTS``) with
``Grounder.evaluate`` (possible and certain sets).

Times are the median of ``--repeat`` runs on this machine. Sections 1 and 1b give both
wall-clock (``time.perf_counter``) and CPU time of this process (``time.process_time``):
on a shared machine the wall time includes waiting for a core, the CPU time does not
(it still rises somewhat under load: caches and cores are shared), so the 1-minute load
average is printed beside them. The other sections are wall-clock.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from pipeline.grounding import Grounder, ground  # noqa: E402
from pipeline.kb import KBObject, KnowledgeBase, Relation  # noqa: E402
from pipeline.language import (  # noqa: E402
    ParserConfig,
    SemanticParser,
    parse_lf,
)

PAPER = [
    "the drink to the right of a food",
    "the food to the left of a drink",
    "I want the drink which is to the left of a food",
    "Tell me what objects are on the table?",
    "I want food",
    "The food is below a box",
]
LONGER = [
    "could you please bring me the drink that is behind the snack which is to the left of "
    "the water",
    "give me the can behind the water and to the right of the amsa, please",
    "the box above the can which is in front of the bottle that is left of a food",
]
# issue 13 B: the constructs beyond the paper
CONSTRUCTS = [
    "the drink that is not a bottle",
    "the food which is not below a box",
    "anything but the water",
    "the leftmost drink",
    "the second bottle from the left",
    "the can nearest to the water",
    "the highest box",
    "the bottle between the pretz and the barbecue chip",
    "the can next to the water",
    "the box that the water is in front of",
    "a drink or a snack",
    "left of the food and behind the snack",
    "bring me all the drinks behind the can",
    "how many drinks are behind the can?",
    "is there a food under a box?",
]
COMPARE = [
    "the drink to the right of a food",
    "I want the drink which is to the left of a food",
    "the food is below a box",
    "tell me what objects are on the table",
    "bring me the snack in front of the bottle that is left of the water",
    "the box above the can which is in front of the bottle that is left of a food",
]
QUERIES = {
    "one variable": "lambda x. drink(x)",
    "two variables": "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)",
    "three variables": "lambda x. exists y. exists z. drink(x) & behind_rel(x, y) & "
                       "snack(y) & left_rel(y, z) & box(z)",
}


def _median_ms(fn: Callable[[], object], repeat: int) -> float:
    return _medians_ms(fn, repeat)[0]


def _medians_ms(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Median wall-clock (``perf_counter``) and CPU (``process_time``) milliseconds."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        cpu.append((time.process_time() - c0) * 1000)
        wall.append((time.perf_counter() - t0) * 1000)
    return statistics.median(wall), statistics.median(cpu)


def random_kb(n: int, seed: int = 0) -> KnowledgeBase:
    """``n`` objects in rows of 10: left/right within a row, front/behind across adjacent
    rows for overlapping slots, every 25th object stacked on its left neighbour."""
    rng = random.Random(seed)
    cats = [("drink", "bottle"), ("drink", "box"), ("food", "can"), ("snack", "box"),
            ("snack", "can"), ("food", "box")]
    objs = [KBObject(i, f"object {i}", rng.choice(cats)) for i in range(1, n + 1)]
    width = 10
    rels: dict[Relation, list[tuple[int, int]]] = {r: [] for r in Relation}
    for i in range(1, n + 1):
        row, col = divmod(i - 1, width)
        for j in range(i + 1, min(n, row * width + width) + 1):
            rels[Relation.LEFT].append((i, j))
        below = i + width
        if below <= n:
            rels[Relation.BEHIND].append((i, below))
            if col + 1 < width and below + 1 <= n:
                rels[Relation.BEHIND].append((i, below + 1))
        if i % 25 == 0 and col > 0:
            rels[Relation.ABOVE].append((i, i - 1))
    # stacked pairs are not also left/right of each other
    stacked = {frozenset(p) for p in rels[Relation.ABOVE]}
    rels[Relation.LEFT] = [p for p in rels[Relation.LEFT] if frozenset(p) not in stacked]
    return KnowledgeBase.create(objs, rels)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--objects", type=int, default=1000)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--learn", action="store_true", help="also run the learning experiments")
    ap.add_argument("--scenes", type=int, default=10)
    args = ap.parse_args(argv)

    kb = KnowledgeBase.loads((REPO / "recordings" / "table1_kb.json").read_text())
    parser = SemanticParser.default()
    grounder = Grounder(kb)
    parser.parse("warm up")
    out: dict[str, Any] = {"parse_and_ground": [], "nltk": [], "grounding": []}

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    out["load_average_1min"] = round(load, 2)
    print(f"1. parse + ground on the Table 1 KB (median ms per query: wall, CPU; load "
          f"average {load:.2f} on {os.cpu_count()} CPUs)")
    for sentence in PAPER + LONGER:
        def query(s: str = sentence) -> frozenset[int]:
            return grounder.ground(parser.parse(s, k=1)[0].lf)

        ms, cpu = _medians_ms(query, args.repeat)
        stats = parser.parse_chart(sentence).stats
        ids = sorted(query())
        out["parse_and_ground"].append({"sentence": sentence, "paper": sentence in PAPER,
                                        "ms": round(ms, 3), "cpu_ms": round(cpu, 3),
                                        "grounding": ids, "combinations": stats.combinations,
                                        "items": stats.items})
        print(f"   {ms:7.2f} ms {cpu:7.2f} cpu  {len(ids):2d} ids  "
              f"{stats.combinations:5d} comb.  {sentence}")
    paper = [r for r in out["parse_and_ground"] if r["paper"]]
    for key, suffix in (("ms", "ms"), ("cpu_ms", "cpu_ms")):
        out[f"paper_median_{suffix}"] = statistics.median(r[key] for r in paper)
        out[f"paper_max_{suffix}"] = max(r[key] for r in paper)
    print(f"   paper sentences: median {out['paper_median_ms']:.2f} ms wall, "
          f"{out['paper_median_cpu_ms']:.2f} ms CPU; max {out['paper_max_ms']:.2f} ms wall, "
          f"{out['paper_max_cpu_ms']:.2f} ms CPU (goal < 5 ms)")
    print("1b. the constructs beyond the paper (issue 13 B), parse + evaluate (median ms: "
          "wall, CPU)")
    out["constructs"] = []
    for sentence in CONSTRUCTS:
        def evaluated(s: str = sentence) -> Any:
            return grounder.evaluate(parser.parse(s, k=1)[0].lf)

        ms, cpu = _medians_ms(evaluated, args.repeat)
        got = evaluated()
        out["constructs"].append({"sentence": sentence, "ms": round(ms, 3),
                                  "cpu_ms": round(cpu, 3),
                                  "grounding": sorted(got.ids), "certain": sorted(got.certain),
                                  "decided": got.decided})
        print(f"   {ms:7.2f} ms {cpu:7.2f} cpu  {sorted(got.ids)!s:22s} "
              f"{'decided' if got.decided else 'undecided'}  {sentence}")
    cms = [r["ms"] for r in out["constructs"]]
    ccpu = [r["cpu_ms"] for r in out["constructs"]]
    out["constructs_median_ms"] = statistics.median(cms)
    out["constructs_median_cpu_ms"] = statistics.median(ccpu)
    print(f"   constructs: median {statistics.median(cms):.2f} ms wall, "
          f"{statistics.median(ccpu):.2f} ms CPU; max {max(cms):.2f} ms wall, "
          f"{max(ccpu):.2f} ms CPU")

    print("2. all parses: ours vs nltk.ccg on the same lexicon (median ms per sentence)")
    try:
        from tests.pipeline.language.nltk_bridge import NltkParser
        ref = NltkParser(parser.lexicon)
    except ImportError as err:
        print(f"   skipped: {err}")
        ref = None
    if ref is not None:
        ours_all = SemanticParser(parser.lexicon, {}, ParserConfig(beam=1000, skipping=False))
        reps = max(3, args.repeat // 10)
        for sentence in COMPARE:
            mine = {p.lf for p in ours_all.parse(sentence, k=1000) if p.category != "PP"}
            theirs = ref.lf_set(sentence)
            t_ours = _median_ms(lambda s=sentence: ours_all.parse(s, k=1000), reps)
            t_nltk = _median_ms(lambda s=sentence: ref.lf_set(s), reps)
            out["nltk"].append({"sentence": sentence, "ours_ms": round(t_ours, 3),
                                "nltk_ms": round(t_nltk, 3), "same_lfs": mine == theirs,
                                "lfs": len(mine)})
            print(f"   ours {t_ours:7.2f} ms  nltk {t_nltk:8.2f} ms  "
                  f"same LFs: {mine == theirs} ({len(mine)})  {sentence}")

    print(f"3. grounding on a random KB of {args.objects} objects (median ms)")
    big = random_kb(args.objects)
    pairs = sum(len(big.pairs(r)) for r in Relation)
    t_index = _median_ms(lambda: Grounder(big), max(3, args.repeat // 10))
    big_grounder = Grounder(big)
    out["kb"] = {"objects": args.objects, "relation_pairs": pairs, "index_ms": round(t_index, 3)}
    print(f"   {pairs} relation pairs; building the index: {t_index:.1f} ms")
    for label, text in QUERIES.items():
        lf = parse_lf(text)
        t_indexed = _median_ms(lambda lf=lf: big_grounder.ground(lf), args.repeat)
        t_once = _median_ms(lambda lf=lf: ground(lf, big), max(3, args.repeat // 10))
        n = len(big_grounder.ground(lf))
        out["grounding"].append({"query": text, "ms_indexed": round(t_indexed, 3),
                                 "ms_with_index_build": round(t_once, 3), "ids": n})
        print(f"   {label:16s} indexed {t_indexed:7.2f} ms, one-off {t_once:7.1f} ms, "
              f"{n} ids")
    if args.learn:
        print(f"4. learning on WEG-style examples from {args.scenes} simulated scenes")
        out["learning"] = learning(args.scenes)
    if args.json:
        print(json.dumps(out, indent=2))
    return 0


PARAPHRASES = [(r"\bdrinks\b", "beverages"), (r"\bdrink\b", "beverage"),
               (r"\bboxes\b", "cartons"), (r"\bbox\b", "carton"),
               (r"\bto the left of\b", "to the left hand side of"),
               (r"\bbehind\b", "at the rear of"), (r"\bunderneath\b", "underneath of")]

# phrases removed from the seed in the "reduced seed" setting
REDUCED_AWAY = ("left of", "on the left of", "on the left side of", "right of",
                "on the right of", "on the right side of", "in back of", "on top of", "over",
                "under", "beneath", "underneath", "give me", "bring me", "get me", "fetch",
                "pass me", "hand me", "could you", "can you", "i need", "i would like")


def learning(n_scenes: int) -> list[dict[str, Any]]:
    import re

    from annotate.generate import generate_examples
    from pipeline.language import SentenceLF, TrainConfig, evaluate, train
    from replay.scenes import simulated_kbs

    records = list(generate_examples(simulated_kbs(n_scenes, 0), seed=0))

    def vary(text: str) -> str:
        for a, b in PARAPHRASES:
            text = re.sub(a, b, text, flags=re.IGNORECASE)
        return text

    seed = SemanticParser.default()
    drop = {e.key for e in seed.lexicon.unique_entries() if " ".join(e.words) in REDUCED_AWAY}
    reduced = seed.with_lexicon(seed.lexicon.without(drop))
    settings = [("paraphrased", vary, seed), ("reduced seed", lambda t: t, reduced)]
    results = []
    for name, rewrite, base in settings:
        tr = [SentenceLF.of(rewrite(r.sentence), r.lf, r.family) for r in records
              if r.split != "test"]
        te = [SentenceLF.of(rewrite(r.sentence), r.lf, r.family) for r in records
              if r.split == "test"]
        before = evaluate(base, te)
        t0 = time.perf_counter()
        report = train(tr, base, TrainConfig(epochs=3))
        seconds = time.perf_counter() - t0
        after = evaluate(report.parser, te)
        results.append({"setting": name, "train": len(tr), "test": len(te),
                        "before": round(before.accuracy, 4), "after": round(after.accuracy, 4),
                        "induced": len(report.induced), "train_seconds": round(seconds, 1),
                        "by_family": after.to_json_dict()["by_family"]})
        print(f"   {name:13s} train {len(tr)}, held-out {len(te)}: exact match "
              f"{before.accuracy:.3f} -> {after.accuracy:.3f} ({len(report.induced)} entries "
              f"induced, {seconds:.1f} s)")
    results.append(_constructs_setting(n_scenes, seed, records))
    return results


def _constructs_setting(n_scenes: int, seed: SemanticParser, paper: list[Any]
                        ) -> dict[str, Any]:
    """Learning the constructs of issue 13 B from examples, and the paper's held-out
    examples after training on both."""
    from annotate.generate import CONSTRUCT_FAMILIES, GeneratorConfig, generate_examples
    from pipeline.language import SentenceLF, TrainConfig, evaluate, predicates, train
    from pipeline.language.ccg import Functor, Primitive
    from pipeline.language.operators import SIGNATURES
    from replay.scenes import simulated_kbs

    config = GeneratorConfig(constructs=CONSTRUCT_FAMILIES)
    records = [r for r in generate_examples(simulated_kbs(n_scenes, 0), seed=0, config=config)
               if r.family in CONSTRUCT_FAMILIES]
    pairs = [SentenceLF.of(r.sentence, r.lf, r.family) for r in records]
    tr = [p for i, p in enumerate(pairs) if i % 3]
    te = [p for i, p in enumerate(pairs) if not i % 3]

    def prims(cat: Any) -> list[str]:
        if isinstance(cat, Primitive):
            return [cat.name + (f"[{cat.feature}]" if cat.feature else "")]
        assert isinstance(cat, Functor)
        return [*prims(cat.result), *prims(cat.arg)]

    new_cats = {"CONJ", "DIR", "REL", "RC", "S[count]", "S[yn]"}
    drop = {e.key for e in seed.lexicon.unique_entries()
            if any(p.name in SIGNATURES for p in predicates(e.semantics))
            or new_cats & set(prims(e.category))}
    reduced = seed.with_lexicon(seed.lexicon.without(drop))
    before = evaluate(reduced, te)
    t0 = time.perf_counter()
    report = train(tr, reduced, TrainConfig(epochs=3))
    seconds = time.perf_counter() - t0
    after = evaluate(report.parser, te)
    print(f"   {'constructs':13s} train {len(tr)}, held-out {len(te)} (seed without "
          f"{len(drop)} construct entries): exact match {before.accuracy:.3f} -> "
          f"{after.accuracy:.3f} ({len(report.induced)} entries induced, {seconds:.1f} s)")
    paper_tr = [SentenceLF.of(r.sentence, r.lf, r.family) for r in paper if r.split != "test"]
    paper_te = [SentenceLF.of(r.sentence, r.lf, r.family) for r in paper if r.split == "test"]
    both = train(paper_tr + tr, seed, TrainConfig(epochs=3)).parser
    paper_before, paper_after = evaluate(seed, paper_te), evaluate(both, paper_te)
    constructs_full = evaluate(both, te)
    print(f"   {'':13s} from the full seed, trained on paper + constructs: paper held-out "
          f"{paper_before.accuracy:.3f} -> {paper_after.accuracy:.3f}, constructs held-out "
          f"{evaluate(seed, te).accuracy:.3f} -> {constructs_full.accuracy:.3f}")
    return {"setting": "constructs", "train": len(tr), "test": len(te),
            "before": round(before.accuracy, 4), "after": round(after.accuracy, 4),
            "induced": len(report.induced), "train_seconds": round(seconds, 1),
            "by_family": after.to_json_dict()["by_family"],
            "paper_test_before": round(paper_before.accuracy, 4),
            "paper_test_after_training_on_both": round(paper_after.accuracy, 4),
            "constructs_test_full_seed_after": round(constructs_full.accuracy, 4)}


if __name__ == "__main__":
    raise SystemExit(main())
