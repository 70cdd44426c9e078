"""``kejia objects``: the object library (learn it from the simulator, show what one holds).

``kejia objects learn -o FILE`` renders the learning instances of the 25 catalogue objects
(``sim.learning``) and writes the library recognition matches against
(``docs/recognition.md``); with the defaults it rebuilds the shipped
``pipeline/perception/objects.lib`` byte for byte. ``kejia objects show [FILE]`` lists a
library's objects (default: the shipped one).
"""

from __future__ import annotations

import argparse

from kejia.commands import run_group

NAME = "objects"
HELP = "learn the object library from rendered learning instances, or show a library"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    learn = sub.add_parser("learn", help="render learning instances and write the library",
                           description="render learning instances of the catalogue objects "
                                       "and write the object library")
    learn.add_argument("-o", "--output", default="objects.lib", metavar="FILE",
                       help="library file to write (default objects.lib; the shipped one is "
                            "pipeline/perception/objects.lib)")
    learn.add_argument("--instances-per-object", type=int, default=32, metavar="N",
                       help="learning views per object (default 32: 800 for the 25 objects, "
                            "about the paper's 794)")
    learn.add_argument("--seed", type=int, default=0, metavar="S",
                       help="seed of the views' poses, lights and noise (default 0)")
    learn.add_argument("--max-features", type=int, default=60, metavar="K",
                       help="strongest SIFT keypoints kept per view (default 60)")
    learn.add_argument("--objects", default=None, metavar="NAMES",
                       help="comma-separated catalogue names (default: all 25)")
    learn.set_defaults(_action=_learn)
    show = sub.add_parser("show", help="list a library's objects",
                          description="list the objects, views and features of a library")
    show.add_argument("file", nargs="?", default=None, metavar="FILE",
                      help="library file (default: the shipped library)")
    show.set_defaults(_action=_show)
    parser.set_defaults(_group_parser=parser)


run = run_group


def _learn(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from annotate.perception_eval import learn_library
    from kejia.progress import progress
    from pipeline.perception.library import LIBRARY_FEATURES, LibraryError
    from recorder.atomic import atomic_output
    from sim.learning import LearningParams
    from sim.objects import CATALOGUE

    names = None if args.objects is None else [
        n.strip() for n in args.objects.split(",") if n.strip()]
    params = LearningParams(instances_per_object=args.instances_per_object, seed=args.seed)
    if args.max_features < 1:
        raise LibraryError(f"--max-features must be >= 1, got {args.max_features}")
    features = replace(LIBRARY_FEATURES, max_features=args.max_features)
    total = len(names if names is not None else CATALOGUE) * params.instances_per_object
    with progress(total, "learning views") as tick:
        library = learn_library(params, names, features, tick)
    data = library.dumps()
    with atomic_output(args.output) as out:
        out.write(data)
    n = len(library.entries)
    print(f"{args.output}: {n} object{'s' if n != 1 else ''}, {library.view_count} views, "
          f"{len(library)} descriptors, {len(data)} bytes")
    return 0


def _show(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from pipeline.perception.library import ObjectLibrary
    from pipeline.perception.recognition import default_library

    lib = default_library() if args.file is None else ObjectLibrary.loads(
        Path(args.file).read_bytes())
    views = np.bincount(lib.view_entry, minlength=len(lib.entries))
    print(f"{'name':<16} {'categories':<14} {'shape':<7} {'size (m)':<20} views descriptors")
    for k, e in enumerate(lib.entries):
        lo, hi = lib.entry_start[k], lib.entry_start[k + 1]
        size = " x ".join(f"{v:.3f}" for v in e.size_m)
        print(f"{e.name:<16} {','.join(e.categories):<14} {e.shape:<7} {size:<20} "
              f"{int(views[k]):>5} {hi - lo:>11}")
    print(f"{len(lib.entries)} objects, {lib.view_count} views, {len(lib)} descriptors")
    return 0
