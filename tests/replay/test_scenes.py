"""Ground-truth KBs of simulated scenes for the generator."""

from __future__ import annotations

import pytest

from pipeline.kb import Relation
from replay.errors import ReplayError
from replay.scenes import scene_kb, simulated_kbs


def test_table1_scene_gives_the_table1_kb(table1_kb) -> None:
    from sim import load_scene

    kb = scene_kb(load_scene("table1"))
    assert [(o.id, o.name, o.categories) for o in kb.objects] == [
        (o.id, o.name, o.categories) for o in table1_kb.objects]
    for rel in Relation:
        assert kb.pairs(rel) == table1_kb.pairs(rel), rel


def test_simulated_kbs_are_deterministic_and_sized() -> None:
    a = list(simulated_kbs(4, seed=9, min_objects=3, max_objects=7))
    b = list(simulated_kbs(4, seed=9, min_objects=3, max_objects=7))
    assert a == b
    assert [s for s, _ in a] == [f"sim-9-{i:04d}" for i in range(4)]
    assert all(3 <= len(kb.objects) <= 7 for _, kb in a)
    assert all(o.position is not None for _, kb in a for o in kb.objects)
    assert a != list(simulated_kbs(4, seed=10, min_objects=3, max_objects=7))


def test_bad_request() -> None:
    with pytest.raises(ReplayError):
        list(simulated_kbs(1, min_objects=5, max_objects=2))
