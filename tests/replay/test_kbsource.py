"""KB sources and schedules: registry, change detection on depth, the default schedule."""

from __future__ import annotations

import numpy as np
import pytest

from recorder.samples import ColorImage, DepthImage
from replay.kbsource import (
    KB_SOURCES,
    SCHEDULES,
    KBSourceError,
    Observation,
    PerceptionSource,
    TurnSchedule,
    make_kb_source,
    make_schedule,
)
from replay.sync import SyncedFrame


def _obs(depth_m: np.ndarray) -> Observation:
    h, w = depth_m.shape
    frame = SyncedFrame(0, 0, ColorImage(0, "kinect_rgb", np.zeros((h, w, 3), np.uint8)),
                        DepthImage(0, "kinect_rgb", np.rint(depth_m * 1000).astype(np.uint16)),
                        None, None)
    return Observation(0, 0, frame)


def test_depth_noise_and_edge_flicker_are_no_change_a_moved_object_is() -> None:
    rng = np.random.default_rng(0)
    z = np.linspace(1.0, 3.5, 240)[:, None].repeat(320, axis=1)
    sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
    before = z + rng.normal(0, 1, z.shape) * sigma
    after = z + rng.normal(0, 1, z.shape) * sigma
    after[::7, ::5] += 0.3  # isolated flicker pixels (depth edges)
    source = PerceptionSource()
    assert not source.changed(_obs(before), _obs(after))
    moved = after.copy()
    moved[100:120, 150:170] -= 0.08  # a 20x20 px object, 8 cm nearer
    assert source.changed(_obs(before), _obs(moved))


def test_turn_schedule_perceives_only_a_changed_scene() -> None:
    source = PerceptionSource()
    flat = _obs(np.full((60, 80), 1.2))
    schedule = TurnSchedule()
    assert schedule.at_turn(flat, None, source)
    assert not schedule.at_turn(_obs(np.full((60, 80), 1.2)), flat, source)
    assert schedule.at_turn(_obs(np.full((60, 80), 1.0)), flat, source)


def test_registries_name_what_they_know() -> None:
    assert set(KB_SOURCES) == {"perception", "ground-truth"}
    assert set(SCHEDULES) == {"turn", "every", "change"}
    with pytest.raises(KBSourceError, match="known: perception, ground-truth"):
        make_kb_source("oracle")
    with pytest.raises(KBSourceError, match="n >= 1"):
        make_schedule("every", 0)


def test_the_light_names_are_the_registries() -> None:
    from replay import names

    assert tuple(KB_SOURCES) == names.KB_SOURCE_NAMES
    assert tuple(SCHEDULES) == names.SCHEDULE_NAMES
    assert names.DEFAULT_KB_SOURCE in KB_SOURCES and names.DEFAULT_SCHEDULE in SCHEDULES
