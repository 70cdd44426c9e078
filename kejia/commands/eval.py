"""``kejia eval``: the paper's evaluation tables (Table 4) on simulated data.

- ``kejia eval recognition``: leave-one-out cross-validation of object recognition over
  the learning instances (``annotate.perception_eval``): TP, FP, total, P, R, F1;
- ``kejia eval perception``: the whole perception pipeline on random simulated scenes
  against their ground truth (``annotate.perception_scenes``): segmentation, recognition and
  relations, and how they fall as noise, clutter and occlusion grow;
- ``kejia eval tables`` / ``kejia eval architecture``: Tables 4 and 5 as files
  (``annotate.tables``) and the architecture test alone (``annotate.architecture``); their
  options and actions are in :mod:`kejia.commands.eval_tables`.
"""

from __future__ import annotations

import argparse

from kejia.commands import run_group
from kejia.commands.eval_tables import add_tables as _add_tables

NAME = "eval"
HELP = ("evaluate recognition, perception, grounding and the whole architecture as in the "
        "paper's Tables 4 and 5")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    rec = sub.add_parser("recognition", help="leave-one-out cross-validation of recognition",
                         description="leave-one-out cross-validation of object recognition "
                                     "over the rendered learning instances")
    rec.add_argument("--instances-per-object", type=int, default=32, metavar="N",
                     help="learning views per object (default 32: 800 views of 25 objects)")
    rec.add_argument("--seed", type=int, default=0, metavar="S",
                     help="seed of the learning views (default 0)")
    rec.add_argument("--objects", default=None, metavar="NAMES",
                     help="comma-separated catalogue names (default: all 25)")
    rec.add_argument("--per-object", action="store_true", help="one row per object too")
    rec.add_argument("--mistakes", action="store_true",
                     help="list every instance not recognised as itself, with the reason")
    rec.set_defaults(_action=_recognition)
    per = sub.add_parser("perception", help="perception on random simulated scenes",
                         description="segmentation, recognition and relations of the "
                                     "perception pipeline on random simulated scenes")
    per.add_argument("--scenes", type=int, default=20, metavar="N",
                     help="random scenes per condition (default 20)")
    per.add_argument("--seed", type=int, default=0, metavar="S",
                     help="seed of the first scene (scene k uses S + k; default 0)")
    per.add_argument("--min-objects", type=int, default=3, metavar="N",
                     help="fewest objects in a scene (default 3)")
    per.add_argument("--max-objects", type=int, default=15, metavar="N",
                     help="most objects in a scene (default 15)")
    per.add_argument("--sweep", action="store_true",
                     help="also sweep noise, clutter and occlusion (many more scenes)")
    per.add_argument("--plot", default=None, metavar="PNG",
                     help="with --sweep: write the sweep's plot to this PNG file")
    per.set_defaults(_action=_perception)
    _add_tables(sub)
    parser.set_defaults(_group_parser=parser)


run = run_group


def _names(text: str | None) -> list[str] | None:
    return None if text is None else [n.strip() for n in text.split(",") if n.strip()]


def _recognition(args: argparse.Namespace) -> int:
    import time

    from annotate.perception_eval import format_counts_table, learning_views, loocv
    from kejia.progress import progress
    from sim.learning import LearningParams
    from sim.objects import CATALOGUE

    names = _names(args.objects)
    params = LearningParams(instances_per_object=args.instances_per_object, seed=args.seed)
    total = len(names if names is not None else CATALOGUE) * params.instances_per_object
    with progress(total, "rendering views") as tick:
        views = learning_views(params, names, tick)
    t0 = time.perf_counter()
    with progress(total, "leave-one-out") as tick:
        result = loocv(views, tick=tick)
    seconds = time.perf_counter() - t0
    rows = [("RCO (simulated)", result.counts)]
    if args.per_object:
        rows += sorted(result.per_object.items())
    print(format_counts_table(rows))
    n = len(result.per_object)
    print(f"\n{len(views)} learning instance{'s' if len(views) != 1 else ''} of {n} "
          f"object{'s' if n != 1 else ''}; {1000 * seconds / max(1, len(views)):.1f} ms per "
          "recognition (features, matching and verification; wall clock)")
    if args.mistakes:
        for true, given, why in result.mistakes:
            print(f"  {true}: {given or 'unknown'}" + (f" ({why})" if why else ""))
    return 0


def _perception(args: argparse.Namespace) -> int:
    from annotate.perception_scenes import (
        SceneEvalParams,
        evaluate_scenes,
        format_scene_table,
        plot_sweep,
        sweep,
    )
    from kejia.progress import progress
    from recorder.atomic import atomic_output

    params = SceneEvalParams(scenes=args.scenes, seed=args.seed,
                             min_objects=args.min_objects, max_objects=args.max_objects)
    with progress(params.scenes, "scenes") as tick:
        result = evaluate_scenes(params, tick=tick)
    print(format_scene_table([("default", result)]))
    if args.sweep:
        with progress(None, "sweep scenes") as tick:
            rows = sweep(params, tick=tick)
        print()
        print(format_scene_table(rows))
        if args.plot:
            png = plot_sweep(rows)
            with atomic_output(args.plot) as out:
                out.write(png)
            print(f"\nplot: {args.plot}")
    return 0
