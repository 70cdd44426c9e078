"""Batch replays: many recordings on a process pool or a Ray cluster, one table of results.

:func:`group_recordings` turns command-line paths into recordings (a folder gives its
``*.mcap`` files; the files ``NAME_000.mcap``, ``NAME_001.mcap``, ... of a split recording
are one recording). :func:`run_batch` replays each with :func:`replay.run.replay_recording`
on ``jobs`` worker processes (a ``spawn`` pool: fresh interpreters, nothing inherited from
the parent's threads) or on Ray (``ray_address``: ``"local"`` starts a local Ray, anything
else is the address of a running cluster). A recording that fails gives a row with
``status`` ``error`` and its message; the others go on. The rows come in input order
whatever the order the workers finish in, so the table (timings aside) is the same for
every runner and number of workers. :func:`write_table` writes it as Parquet and CSV.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import polars as pl

from pipeline.errors import PipelineError
from recorder.atomic import atomic_output
from recorder.errors import RecorderError
from replay.engine import ReplayConfig
from replay.errors import ReplayError

__all__ = ["TIMING_COLUMNS", "BatchJob", "group_recordings", "run_batch", "run_job",
           "write_table"]

TIMING_COLUMNS = ("wall_s", "x_real_time")
"""Columns that hold measured times (they differ from run to run)."""

_SPLIT = re.compile(r"^(?P<stem>.+)_(?P<index>\d{3})$")


@dataclass(frozen=True, slots=True)
class BatchJob:
    """One recording of a batch: its files and where its outputs go (``None``: nowhere)."""

    name: str
    paths: tuple[str, ...]
    derived: str | None = None
    summary: str | None = None
    recover: bool = False


def group_recordings(paths: Sequence[str | Path], *, merge: bool = False
                     ) -> list[tuple[str, tuple[Path, ...]]]:
    """``(name, files)`` per recording, in the order of ``paths`` (see the module doc)."""
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(p.glob("*.mcap"))
            if not found:
                raise ReplayError(f"{p} holds no .mcap files")
            files.extend(found)
        else:
            files.append(p)
    if merge and files:
        return [(files[0].stem, tuple(files))]
    groups: dict[tuple[Path, str], list[Path]] = {}
    for f in files:
        m = _SPLIT.match(f.stem)
        key = (f.parent, m.group("stem")) if m else (f.parent, f.stem + "\0" + f.name)
        groups.setdefault(key, []).append(f)
    out = []
    for (_, stem), members in groups.items():
        name = stem.split("\0")[0]
        out.append((name, tuple(sorted(members))))
    return out


def run_job(job: BatchJob, config: ReplayConfig) -> dict[str, Any]:
    """Replay one job; never raises for a bad recording (the row says what went wrong)."""
    from replay.run import replay_recording

    row: dict[str, Any] = {"recording": job.name, "files": len(job.paths)}
    try:
        run = replay_recording(job.paths, config, derived_path=job.derived,
                               summary_path=job.summary, recover=job.recover)
    except (ReplayError, RecorderError, PipelineError, OSError) as err:
        return {**row, "status": "error", "error": str(err), "digest": None}
    except Exception as err:  # a bug in a stage must not stop the batch either
        return {**row, "status": "error", "error": f"{type(err).__name__}: {err}",
                "digest": None}
    counts = dict(run.row)
    lengths = counts.pop("plan_lengths")
    return {**row, "status": "ok", "error": None, "digest": run.digest, **counts,
            "plan_lengths": ",".join(map(str, lengths)),
            "wall_s": run.timings.get("wall_s"), "x_real_time": run.timings.get("x_real_time")}


_SCHEMA: dict[str, Any] = {
    "recording": pl.String, "files": pl.Int64, "status": pl.String, "error": pl.String,
    "digest": pl.String, "turns": pl.Int64, "groundings": pl.Int64,
    "unique_groundings": pl.Int64, "kbs": pl.Int64, "plans": pl.Int64,
    "plan_lengths": pl.String, "skips": pl.Int64, "messages": pl.Int64, "frames": pl.Int64,
    "wall_s": pl.Float64, "x_real_time": pl.Float64,
}


def _table(rows: list[dict[str, Any]]) -> pl.DataFrame:
    return pl.DataFrame([{k: r.get(k) for k in _SCHEMA} for r in rows], schema=_SCHEMA,
                        orient="row")


def _ray_rows(jobs: Sequence[BatchJob], config: ReplayConfig, address: str,
              tick: Callable[[int], None] | None) -> list[dict[str, Any]]:
    try:
        import ray
    except ImportError as err:  # pragma: no cover - ray is a dependency
        raise ReplayError("--ray needs the ray package (pip install ray)") from err
    started = not ray.is_initialized()
    if started:
        ray.init(address=None if address == "local" else address, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    try:
        remote = ray.remote(run_job)
        refs = [remote.remote(job, config) for job in jobs]
        rows: list[dict[str, Any] | None] = [None] * len(refs)
        index = {ref: i for i, ref in enumerate(refs)}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                rows[index[ref]] = ray.get(ref)
                if tick is not None:
                    tick(1)
    finally:
        if started:
            ray.shutdown()
    return [r for r in rows if r is not None]


def run_batch(jobs: Sequence[BatchJob], config: ReplayConfig, *, workers: int = 1,
              ray_address: str | None = None, tick: Callable[[int], None] | None = None
              ) -> pl.DataFrame:
    """The results table of ``jobs`` (one row each, in order; see the module docstring)."""
    if workers < 1:
        raise ReplayError(f"--jobs must be >= 1, not {workers}")
    if ray_address is not None:
        return _table(_ray_rows(jobs, config, ray_address, tick))
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    if workers == 1 or len(jobs) == 1:
        for i, job in enumerate(jobs):
            rows[i] = run_job(job, config)
            if tick is not None:
                tick(1)
    else:
        ctx = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            futures = {pool.submit(run_job, job, config): i for i, job in enumerate(jobs)}
            for fut in concurrent.futures.as_completed(futures):
                rows[futures[fut]] = fut.result()
                if tick is not None:
                    tick(1)
    return _table([r for r in rows if r is not None])


def write_table(table: pl.DataFrame, stem: str | Path) -> tuple[Path, Path]:
    """``STEM.parquet`` and ``STEM.csv`` (``stem`` may end in either suffix)."""
    base = Path(stem)
    if base.suffix in (".parquet", ".csv"):
        base = base.with_suffix("")
    parquet, csv = base.with_suffix(".parquet"), base.with_suffix(".csv")
    with atomic_output(parquet) as out:
        table.write_parquet(out)
    with atomic_output(csv) as out:
        table.write_csv(out)
    return parquet, csv
