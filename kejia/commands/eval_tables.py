"""``kejia eval tables``, ``architecture`` and ``grounding``: the paper's Tables 4 and 5.

Not a top-level command: :mod:`kejia.commands.eval` adds both actions with
:func:`add_tables`. The work is :func:`annotate.tables.compute_tables` (written by
:func:`annotate.tables_render.write_tables`) and :func:`annotate.architecture.run_architecture`;
``docs/evaluation.md`` documents both.
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["add_tables", "tables_config"]


def _users(text: str) -> int:
    from annotate.users import DEFAULT_USERS

    try:
        n = int(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from err
    if not 1 <= n <= len(DEFAULT_USERS):
        raise argparse.ArgumentTypeError(f"need 1 to {len(DEFAULT_USERS)} users, got {n}")
    return n


def _architecture_options(p: argparse.ArgumentParser) -> None:
    from annotate.architecture import KB_SOURCES

    p.add_argument("--users", type=_users, default=3, metavar="N",
                   help="simulated users, the first N of annotate.users.DEFAULT_USERS "
                        "(default 3, as in the paper)")
    p.add_argument("--dialogues", type=int, default=10, metavar="N",
                   help="dialogues per user, each in a new random scene (default 10)")
    p.add_argument("--kb-source", choices=sorted(KB_SOURCES), default="perception",
                   help="where the robot's KB comes from (default perception)")
    p.add_argument("--objects", dest="scene_objects", default="6:10", metavar="MIN:MAX",
                   help="objects per architecture scene (default 6:10)")
    p.add_argument("--max-turns", type=int, default=8, metavar="N",
                   help="user turns before a dialogue counts as failed (default 8)")
    p.add_argument("--min-confidence", type=float, default=0.5, metavar="C",
                   help="the robot asks to repeat a turn heard with ASR confidence below C "
                        "(default 0.5)")


def add_tables(sub: Any) -> None:
    """Add the ``tables`` and ``architecture`` actions to ``kejia eval``'s sub-parsers."""
    tab = sub.add_parser("tables", help="write the paper's Tables 4 and 5 (markdown, CSV, PNG)",
                         description="Table 4 (recognition by leave-one-out, relations on "
                                     "one-relation logical forms) and Table 5 (grounding "
                                     "before and after training, the architecture test), "
                                     "from seeds, the same bytes on every run")
    tab.add_argument("--out", required=True, metavar="DIR",
                     help="folder for table4.md/.csv/.png, table5.md, table5_*.csv, "
                          "table5.png, architecture.jsonl and config.json")
    tab.add_argument("--seed", type=int, default=0, metavar="S",
                     help="seed of every part: views, scenes, sentences, users (default 0)")
    tab.add_argument("--instances-per-object", type=int, default=32, metavar="N",
                     help="learning views per object for the leave-one-out (default 32)")
    tab.add_argument("--recognition-objects", default=None, metavar="NAMES",
                     help="comma-separated catalogue names for the leave-one-out "
                          "(default: all 25)")
    tab.add_argument("--relation-scenes", type=int, default=20, metavar="N",
                     help="perceived random scenes for the relations (default 20)")
    tab.add_argument("--grounding-scenes", type=int, default=20, metavar="N",
                     help="simulated scenes of the generated WEG dataset (default 20)")
    tab.add_argument("--grounding-objects", default="6:12", metavar="MIN:MAX",
                     help="objects per scene of the generated WEG dataset (default 6:12)")
    tab.add_argument("--epochs", type=int, default=5, metavar="N",
                     help="perceptron epochs of the parser training (default 5)")
    tab.add_argument("--jobs", type=int, default=1, metavar="N",
                     help="worker processes for the independent parts (default 1; the "
                          "tables are the same bytes whatever N)")
    tab.add_argument("--no-genlex", action="store_true",
                     help="train weights only, induce no lexical entries (default: induce)")
    tab.add_argument("--dataset", action="append", default=None, metavar="DATASET",
                     help="Table 5's grounding on this kejia.weg dataset (.jsonl, .parquet or "
                          "an annotated scene folder; its confirmed examples, split 'test' "
                          "held out) instead of a generated one; repeatable (default: "
                          "generated)")
    _architecture_options(tab)
    tab.set_defaults(_action=_tables)
    gro = sub.add_parser("grounding", help="held-out grounding and exact match before and "
                                           "after training the parser",
                         description="train the parser on a dataset's examples not held out "
                                     "and report grounding P/R/F1 and exact match on the "
                                     "held-out ones, before and after")
    gro.add_argument("--dataset", action="append", default=None, metavar="DATASET",
                     help="kejia.weg dataset (.jsonl, .parquet or an annotated scene folder "
                          "from kejia annotate extract); repeatable (default: a generated "
                          "one, see --scenes)")
    gro.add_argument("--scenes", type=int, default=20, metavar="N",
                     help="without --dataset: simulated scenes to generate (default 20)")
    gro.add_argument("--objects", dest="grounding_objects", default="6:12", metavar="MIN:MAX",
                     help="without --dataset: objects per scene (default 6:12)")
    gro.add_argument("--seed", type=int, default=0, metavar="S",
                     help="seed of the scenes, sentences and training order (default 0)")
    gro.add_argument("--epochs", type=int, default=5, metavar="N",
                     help="perceptron epochs (default 5)")
    gro.set_defaults(_action=_grounding)
    arch = sub.add_parser("architecture", help="the architecture test: simulated users talk "
                                               "the robot into handing objects over",
                          description="simulated users with their phrasing styles and ASR "
                                      "noise, the dialogue manager, the planner and plan "
                                      "execution in the simulator")
    arch.add_argument("--seed", type=int, default=0, metavar="S",
                      help="seed of the scenes and the users (default 0)")
    arch.add_argument("--model", metavar="FILE",
                      help="parser model (.json) or lexicon (.ccg); default: the seed lexicon "
                           "(kejia eval tables uses the parser it trains)")
    arch.add_argument("--transcripts", action="store_true",
                      help="print every dialogue, turn by turn")
    _architecture_options(arch)
    arch.set_defaults(_action=_architecture)


def _objects_range(text: str, option: str = "--objects") -> tuple[int, int]:
    from annotate.errors import AnnotateError

    lo, sep, hi = text.partition(":")
    try:
        a = int(lo)
        b = int(hi) if sep else a
    except ValueError as err:
        raise AnnotateError(f"{option}: expected MIN:MAX or N, got {text!r}") from err
    return a, b


def _architecture_config(args: argparse.Namespace) -> Any:
    from annotate.architecture import ArchitectureConfig
    from annotate.users import DEFAULT_USERS

    lo, hi = _objects_range(args.scene_objects)
    return ArchitectureConfig(users=DEFAULT_USERS[:args.users], dialogues=args.dialogues,
                              seed=args.seed, min_objects=lo, max_objects=hi,
                              max_turns=args.max_turns, min_confidence=args.min_confidence,
                              kb_source=args.kb_source)


def tables_config(args: argparse.Namespace) -> Any:
    """The :class:`annotate.tables.TablesConfig` of ``kejia eval tables``' arguments."""
    from annotate.tables import RecognitionConfig, TablesConfig
    from annotate.tables_grounding import GroundingConfig
    from annotate.tables_relations import RelationConfig

    names = None if args.recognition_objects is None else tuple(
        n.strip() for n in args.recognition_objects.split(",") if n.strip())
    glo, ghi = _objects_range(args.grounding_objects, "--grounding-objects")
    return TablesConfig.seeded(
        args.seed,
        recognition=RecognitionConfig(instances_per_object=args.instances_per_object,
                                      objects=names),
        relations=RelationConfig(scenes=args.relation_scenes),
        grounding=GroundingConfig(scenes=args.grounding_scenes, epochs=args.epochs,
                                  min_objects=glo, max_objects=ghi,
                                  dataset=tuple(args.dataset) if args.dataset else None,
                                  genlex=not args.no_genlex),
        architecture=_architecture_config(args))


def _tables(args: argparse.Namespace) -> int:
    from annotate.tables import compute_tables
    from annotate.tables_render import table4_markdown, table5_markdown, write_tables
    from kejia.progress import progress

    config = tables_config(args)
    with progress(None, "tables") as tick:
        result = compute_tables(config, tick=lambda _stage, n: tick(n), jobs=args.jobs)
    paths = write_tables(result, args.out)
    print(table4_markdown(result))
    print(table5_markdown(result))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _grounding(args: argparse.Namespace) -> int:
    from annotate.tables_grounding import GroundingConfig, evaluate_grounding
    from kejia.progress import progress

    lo, hi = _objects_range(args.grounding_objects)
    config = GroundingConfig(scenes=args.scenes, seed=args.seed, epochs=args.epochs,
                             min_objects=lo, max_objects=hi,
                             dataset=tuple(args.dataset) if args.dataset else None)
    with progress(config.epochs + 1, "training") as tick:
        res = evaluate_grounding(config, progress=lambda _e, _m, _n: tick(1))
    s = res.summary
    print(f"{res.source}: trained on {s.train_examples} example"
          f"{'s' if s.train_examples != 1 else ''}, {s.test_examples} held out")
    print(f"{'held-out':<14} {'TP':>5} {'FP':>5} {'Total':>6} {'P':>5} {'R':>5} {'F1':>5} "
          f"{'exact match':>12}")
    for name, c, em in (("seed lexicon", res.base, s.test_exact_match_base),
                        ("trained", res.trained, s.test_exact_match)):
        exact = f"{em.correct}/{em.n}" if em else "-"
        print(f"{name:<14} {c.tp:>5} {c.fp:>5} {c.total:>6} {c.precision:>5.2f} "
              f"{c.recall:>5.2f} {c.f1:>5.2f} {exact:>12}")
    return 0


def _architecture(args: argparse.Namespace) -> int:
    from annotate.architecture import run_architecture
    from annotate.tables import PAPER
    from kejia.commands._inputs import load_parser
    from kejia.progress import progress

    config = _architecture_config(args)
    parser = load_parser(args.model)
    with progress(len(config.users) * config.dialogues, "dialogues") as tick:
        result = run_architecture(config, parser, tick=tick)
    print(f"{'user':<8} {'groups':>6} {'correct':>7} {'queries':>9}  style")
    for u in result.users:
        print(f"{u.name:<8} {u.total_groups:>6} {u.correct_groups:>7} "
              f"{u.correct_queries:>4}/{u.total_queries:<4}  {u.style}")
        if args.transcripts:
            for d in u.dialogues:
                verdict = "correct" if d.correct else f"wrong: {d.reason}"
                print(f"  dialogue {d.index} in {d.scene} ({d.objects} objects), wants "
                      f"{d.target} ({d.target_name}): {verdict}")
                for t in d.turns:
                    heard = "" if t.heard == t.said else f"  [heard: {t.heard}]"
                    print(f"    U: {t.said}{heard}  (confidence {t.confidence:.2f})")
                    print(f"    R: {t.reply}")
                if d.plan:
                    print(f"    plan: {d.plan}")
    paper = PAPER["architecture"]
    groups, correct = sum(r[1] for r in paper), sum(r[2] for r in paper)
    print(f"correct groups {result.correct_groups}/{result.total_groups} = "
          f"{result.group_rate:.2f} (paper: {correct}/{groups} = {correct / groups:.2f}); mean "
          f"correct/total queries {result.query_rate:.2f}")
    return 0
