"""Regression checks: a replay's JSON summary against a golden one, as readable differences.

:func:`compare_summaries` returns one line per difference, in the words of the domain:
which configuration value changed, which turn replied differently, which KB row
(object, relation) differs, which plan step; anything else by its JSON path. An empty
list means the outputs are the same. :func:`load_golden` reads a golden file with errors
that name it.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from replay.errors import ReplayError

__all__ = ["GOLDEN_SUFFIX", "GoldenCase", "GoldenError", "check_golden", "compare_summaries",
           "flat_differences", "golden_cases", "kb_differences", "load_golden"]

_MAX_LINES = 200


class GoldenError(ReplayError):
    """A golden file that cannot be read, or outputs that differ from it."""


def load_golden(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise GoldenError(f"cannot read golden file {p}: {err.strerror} (kejia replay REC "
                          f"--expect {p} --update-golden writes it)") from err
    except json.JSONDecodeError as err:
        raise GoldenError(f"golden file {p} is not valid JSON: {err}") from err
    if not isinstance(data, dict) or not str(data.get("format", "")).startswith("kejia.replay/"):
        raise GoldenError(f"{p} is not a replay summary (format kejia.replay/1)")
    return data


def _show(v: Any) -> str:
    return json.dumps(v, ensure_ascii=False)


def flat_differences(a: Any, b: Any, path: str = "") -> Iterator[str]:
    """``path: a -> b`` for every leaf that differs (lists element by element)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for k in list(a) + [k for k in b if k not in a]:
            sub = f"{path}.{k}" if path else str(k)
            if k not in b:
                yield f"{sub}: {_show(a[k])} -> (absent)"
            elif k not in a:
                yield f"{sub}: (absent) -> {_show(b[k])}"
            else:
                yield from flat_differences(a[k], b[k], sub)
        return
    if isinstance(a, list) and isinstance(b, list) and not (
            all(not isinstance(x, dict | list) for x in a + b)):
        for i in range(max(len(a), len(b))):
            sub = f"{path}[{i}]"
            if i >= len(b):
                yield f"{sub}: {_show(a[i])} -> (absent)"
            elif i >= len(a):
                yield f"{sub}: (absent) -> {_show(b[i])}"
            else:
                yield from flat_differences(a[i], b[i], sub)
        return
    if a != b:
        yield f"{path}: {_show(a)} -> {_show(b)}"


def _at(entry: Mapping[str, Any], start: int | None) -> str:
    log_ns = entry.get("log_ns")
    if isinstance(log_ns, int) and start is not None:
        return f" at {(log_ns - start) / 1e9:.3f} s"
    return ""


def _turns(want: list[Any], got: list[Any], start: int | None) -> Iterator[str]:
    for i in range(max(len(want), len(got))):
        if i >= len(got):
            yield f"turn {want[i].get('turn')} ({want[i].get('user')!r}): missing now"
            continue
        if i >= len(want):
            yield f"turn {got[i].get('turn')} ({got[i].get('user')!r}): new"
            continue
        w, g = want[i], got[i]
        head = f"turn {w.get('turn')} ({w.get('user')!r}{_at(w, start)})"
        for key in list(w) + [k for k in g if k not in w]:
            if w.get(key) != g.get(key):
                yield f"{head}: {key}: {_show(w.get(key))} -> {_show(g.get(key))}"


def _kb_rows(kb: Mapping[str, Any]) -> dict[int, Mapping[str, Any]]:
    return {int(o["id"]): o for o in kb.get("objects", [])}


def kb_differences(want: Any, got: Any, *, geometry: bool = False) -> list[str]:
    """Differences between two :class:`~pipeline.kb.KnowledgeBase` values, row by row
    (objects by id: name, categories, relations; positions and sizes with ``geometry``)."""
    keys = None if geometry else {"name", "categories", "relations"}
    return [line.removeprefix("kb 1: ").removeprefix("kb 1, ")
            for line in _kbs([{"kb": want.to_json_dict()}], [{"kb": got.to_json_dict()}],
                             None, keys)]


def _kbs(want: list[Any], got: list[Any], start: int | None,
         keys: set[str] | None = None) -> Iterator[str]:
    for i in range(max(len(want), len(got))):
        if i >= len(got):
            yield f"kb {i + 1}{_at(want[i], start)}: missing now"
            continue
        if i >= len(want):
            yield f"kb {i + 1}{_at(got[i], start)}: new"
            continue
        head = f"kb {i + 1}{_at(want[i], start)}"
        for key in ("log_ns", "source"):
            if want[i].get(key) != got[i].get(key):
                yield f"{head}: {key}: {_show(want[i].get(key))} -> {_show(got[i].get(key))}"
        w, g = _kb_rows(want[i].get("kb", {})), _kb_rows(got[i].get("kb", {}))
        for oid in sorted(set(w) | set(g)):
            if oid not in g:
                yield f"{head}: object {oid} ({w[oid].get('name')}): missing now"
            elif oid not in w:
                yield f"{head}: object {oid} ({g[oid].get('name')}): new"
            else:
                row = f"{head}, object {oid} ({w[oid].get('name')})"
                wr, gr = w[oid].get("relations", {}), g[oid].get("relations", {})
                for rel in sorted(set(wr) | set(gr)):
                    if wr.get(rel, []) != gr.get(rel, []):
                        yield f"{row}: {rel}: {_show(wr.get(rel, []))} -> {_show(gr.get(rel, []))}"
                for key in sorted(set(w[oid]) | set(g[oid]) - {"relations"}):
                    if keys is not None and key not in keys:
                        continue
                    if key != "relations" and w[oid].get(key) != g[oid].get(key):
                        yield (f"{row}: {key}: {_show(w[oid].get(key))} -> "
                               f"{_show(g[oid].get(key))}")


def _plans(want: list[Any], got: list[Any]) -> Iterator[str]:
    for i in range(max(len(want), len(got))):
        if i >= len(got):
            yield f"plan {i + 1} (target {want[i].get('target')}): missing now"
            continue
        if i >= len(want):
            yield f"plan {i + 1} (target {got[i].get('target')}): new: {got[i].get('plan')}"
            continue
        w, g = want[i], got[i]
        head = f"plan {i + 1} (turn {w.get('turn')}, target {w.get('target')})"
        ws, gs = w.get("steps") or [], g.get("steps") or []
        if len(ws) != len(gs):
            yield f"{head}: {len(ws)} steps -> {len(gs)} steps"
        for j in range(min(len(ws), len(gs))):
            if ws[j] != gs[j]:
                yield f"{head}: step {j}: {ws[j]} -> {gs[j]}"
        for key in ("target", "goal", "error"):
            if w.get(key) != g.get(key):
                yield f"{head}: {key}: {_show(w.get(key))} -> {_show(g.get(key))}"
        for line in flat_differences(w.get("stats"), g.get("stats"), "stats"):
            yield f"{head}: {line}"


def compare_summaries(want: Mapping[str, Any], got: Mapping[str, Any]) -> list[str]:
    """Readable differences between a golden summary and a new one (empty: the same)."""
    start = want.get("start_ns") if isinstance(want.get("start_ns"), int) else None
    lines: list[str] = []
    lines += [f"config: {d.removeprefix('config.')}"
              for d in flat_differences(want.get("config"), got.get("config"), "config")]
    lines += _kbs(list(want.get("kbs") or []), list(got.get("kbs") or []), start)
    lines += _turns(list(want.get("turns") or []), list(got.get("turns") or []), start)
    lines += _plans(list(want.get("plans") or []), list(got.get("plans") or []))
    special = {"config", "kbs", "turns", "plans"}
    rest_w = {k: v for k, v in want.items() if k not in special}
    rest_g = {k: v for k, v in got.items() if k not in special}
    lines += flat_differences(rest_w, rest_g)
    if len(lines) > _MAX_LINES:
        lines = [*lines[:_MAX_LINES], f"... and {len(lines) - _MAX_LINES} more differences"]
    return lines


# ---------------------------------------------------------------------- golden cases
@dataclass(frozen=True, slots=True)
class GoldenCase:
    """A golden file ``NAME.golden.json`` and the recording files it was made from."""

    golden: Path
    recordings: tuple[Path, ...]

    @property
    def name(self) -> str:
        return self.golden.name.removesuffix(GOLDEN_SUFFIX)


GOLDEN_SUFFIX = ".golden.json"


def golden_cases(folder: str | Path) -> list[GoldenCase]:
    """Every ``*.golden.json`` of ``folder`` with its recordings (named in the golden file,
    looked up beside it), sorted by name."""
    cases = []
    for golden in sorted(Path(folder).glob(f"*{GOLDEN_SUFFIX}")):
        data = load_golden(golden)
        names = data.get("recordings") or [golden.name.removesuffix(GOLDEN_SUFFIX) + ".mcap"]
        cases.append(GoldenCase(golden, tuple(golden.parent / str(n) for n in names)))
    return cases


def check_golden(case: GoldenCase) -> list[str]:
    """Replay ``case`` with the configuration its golden file records; the differences."""
    from replay.engine import ReplayConfig
    from replay.run import replay_recording

    want = load_golden(case.golden)
    config = ReplayConfig.from_json_dict(want.get("config") or {})
    missing = [p for p in case.recordings if not p.is_file()]
    if missing:
        raise GoldenError(f"{case.golden}: recording {missing[0]} not found")
    return compare_summaries(want, replay_recording(case.recordings, config).summary)
