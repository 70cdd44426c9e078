"""The text ``kejia replay`` prints for one recording: transcript, plans, what was skipped."""

from __future__ import annotations

from typing import Any

from replay.run import ReplayRun

__all__ = ["format_run"]


def _n(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


def _t(log_ns: Any, start: Any) -> str:
    if isinstance(log_ns, int) and isinstance(start, int):
        return f"{(log_ns - start) / 1e9:7.3f} s"
    return "       ?"


def format_run(run: ReplayRun) -> str:
    """Human-readable lines of a replay (no timings: those go to stderr)."""
    s = run.summary
    start = s.get("start_ns")
    cfg = s["config"]
    lines = [f"recording: {', '.join(run.recordings)} ({_n(s['messages'], 'message')} read)",
             f"knowledge base: {cfg['kb_source']} at schedule {cfg['schedule']!r}, "
             f"{_n(len(s['kbs']), 'snapshot')}"]
    if s.get("sync") is not None:
        sync = s["sync"]
        lines.append(f"sync: {_n(sync['frames'], 'Kinect frame')} ({sync['rgb_unpaired']} colour "
                     f"and {sync['depth_unpaired']} depth images unpaired, "
                     f"{sync['without_hires']} without 1394 image, "
                     f"{sync['without_transforms']} without transforms, "
                     f"{sync['without_calibration']} without calibration)")
    for kb in s["kbs"]:
        lines.append(f"  {_t(kb['log_ns'], start)}  KB of "
                     f"{_n(len(kb['kb']['objects']), 'object')} ({kb['source']})")
    lines.append("dialogue:")
    for turn in s["turns"]:
        lines.append(f"  {_t(turn['log_ns'], start)}  U: {turn['user']}")
        lines.append(f"             R: {turn['reply']}")
    if not s["turns"]:
        lines.append("  (no user turn was replied to)")
    for plan in s["plans"]:
        what = plan.get("plan") or f"no plan: {plan['error']}"
        lines.append(f"plan (turn {plan['turn']}, {plan['goal']} {plan['target']}): {what}")
    for skip in s["skips"]:
        lines.append(f"skipped: {skip['stage']}: {skip['reason']}")
    if s["unknown_topics"]:
        listed = ", ".join(f"{t} ({schema})" for t, schema in s["unknown_topics"].items())
        lines.append(f"topics not of the KeJia log format, not replayed: {listed}")
    return "\n".join(lines)
