"""Batches: recordings grouped from paths; a spawn pool and Ray give the serial table."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import polars as pl
import pytest

from replay.batch import TIMING_COLUMNS, BatchJob, group_recordings, run_batch, write_table
from replay.engine import ReplayConfig


def _make_recordings(folder: Path, n: int) -> list[Path]:
    """``n`` small simulated recordings: random table-top scenes, ground truth at 2 Hz on a
    reduced Kinect image, a query and a request for one object, 1 s long."""
    from recorder import FixedLatency, RecorderOptions, record
    from sim.generate import random_scene
    from sim.scene import DialogueLine
    from sim.source import open_sim_source

    paths = []
    for seed in range(n):
        scene = random_scene(seed, 5, name=f"batch-{seed}")
        target = scene.objects[seed % len(scene.objects)]
        k = scene.sensors.kinect
        small = dataclasses.replace(k, width=80, height=60, fx=k.fx / 8, fy=k.fy / 8,
                                    cx=39.5, cy=29.5)
        scene = dataclasses.replace(
            scene, sensors=dataclasses.replace(scene.sensors, kinect=small),
            dialogue=(DialogueLine(0.2, "user", "Tell me what objects are on the table?"),
                      DialogueLine(0.6, "user", f"I want the {target.name}")))
        source = open_sim_source(scene, topics=["/sim/ground_truth", "/dialogue"],
                                 rates={"kinect": 2})
        path = folder / f"batch-{seed}.mcap"
        record(source, path, 1.0, RecorderOptions(clock=FixedLatency()))
        paths.append(path)
    return paths


@pytest.fixture(scope="module")
def six(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    return _make_recordings(tmp_path_factory.mktemp("six"), 6)


def _jobs(paths: list[Path], broken: Path | None = None) -> list[BatchJob]:
    files = [*paths, *([broken] if broken else [])]
    return [BatchJob(name, tuple(map(str, fs))) for name, fs in group_recordings(files)]


def _compared(table: pl.DataFrame) -> pl.DataFrame:
    return table.drop(TIMING_COLUMNS)


def test_split_files_are_one_recording_and_folders_are_expanded(tmp_path: Path) -> None:
    for name in ("a_000.mcap", "a_001.mcap", "b.mcap"):
        (tmp_path / name).write_bytes(b"")
    groups = group_recordings([tmp_path])
    assert [(n, [p.name for p in fs]) for n, fs in groups] == [
        ("a", ["a_000.mcap", "a_001.mcap"]), ("b", ["b.mcap"])]
    assert group_recordings([tmp_path / "b.mcap", tmp_path / "a_000.mcap"], merge=True)[0][1] == (
        tmp_path / "b.mcap", tmp_path / "a_000.mcap")


@pytest.mark.slow
def test_the_pool_gives_the_serial_table_and_a_bad_recording_does_not_stop_it(
        six: list[Path], tmp_path: Path) -> None:
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"not an mcap file")
    jobs = _jobs(six, broken)
    serial = run_batch(jobs, ReplayConfig(), workers=1)
    pooled = run_batch(jobs, ReplayConfig(), workers=2)
    assert _compared(serial).equals(_compared(pooled))
    assert serial["recording"].to_list() == [*(f"batch-{i}" for i in range(6)), "broken"]
    assert serial["status"].to_list() == ["ok"] * 6 + ["error"]
    assert "broken.mcap" in serial["error"][6]
    assert serial.filter(pl.col("status") == "ok")["turns"].to_list() == [2] * 6
    assert serial["digest"].n_unique() == 7  # six different scenes (and a null)
    parquet, csv = write_table(serial, tmp_path / "results")
    assert _compared(pl.read_parquet(parquet)).equals(_compared(serial))
    assert pl.read_csv(csv).height == 7


@pytest.mark.slow
def test_ray_gives_the_serial_table(six: list[Path]) -> None:
    pytest.importorskip("ray")
    jobs = _jobs(six)
    serial = run_batch(jobs, ReplayConfig(), workers=1)  # the pool's table (test above)
    on_ray = run_batch(jobs, ReplayConfig(), ray_address="local")
    assert _compared(on_ray).equals(_compared(serial))
    assert on_ray["status"].to_list() == ["ok"] * 6
