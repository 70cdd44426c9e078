"""Knowledge bases of simulated scenes: the ground truth the WEG generator describes.

The replay is where the simulator (``sim``) meets the pipeline. A scene's KB takes the
one path every ground-truth KB takes: the scene's ground-truth records
(:meth:`sim.SceneSpec.ground_truth_objects`, what ``/sim/ground_truth`` carries) through
:func:`replay.groundtruth.kb_from_objects`, which is exactly the KB the robot would build
from a perfect perception. Everything else in :mod:`annotate` works on
:class:`~pipeline.kb.KnowledgeBase` values and does not know where they came from.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from pipeline.kb import KnowledgeBase
from replay.errors import ReplayError
from replay.groundtruth import kb_from_objects
from sim import SceneSpec, SimError, random_scene

__all__ = ["scene_kb", "simulated_kbs"]


def scene_kb(scene: SceneSpec) -> KnowledgeBase:
    """The ground-truth KB of a simulated scene (the boxes of its ground truth)."""
    return kb_from_objects(scene.ground_truth_objects())


def simulated_kbs(n_scenes: int, seed: int = 0, min_objects: int = 6,
                  max_objects: int = 12) -> Iterator[tuple[str, KnowledgeBase]]:
    """``(scene_id, kb)`` of ``n_scenes`` random scenes, deterministic in ``seed``.

    Scene ``i`` has between ``min_objects`` and ``max_objects`` catalogue objects and is
    ``sim.random_scene`` with a seed derived from ``(seed, i)``; its id
    is ``sim-<seed>-<i>``.
    """
    if n_scenes < 0 or seed < 0 or not 1 <= min_objects <= max_objects:
        raise ReplayError(f"bad scene request: {n_scenes} scenes, seed {seed}, "
                            f"{min_objects}..{max_objects} objects (need n >= 0, seed >= 0, "
                            f"1 <= min <= max)")
    for i in range(n_scenes):
        rng = np.random.default_rng([seed, i])
        n_objects = int(rng.integers(min_objects, max_objects + 1))
        scene_seed = int(rng.integers(0, 2**31 - 1))
        scene_id = f"sim-{seed}-{i:04d}"
        try:
            scene = random_scene(scene_seed, n_objects, name=scene_id)
        except SimError as err:
            raise ReplayError(f"scene {scene_id}: {err}") from err
        yield scene_id, scene_kb(scene)
