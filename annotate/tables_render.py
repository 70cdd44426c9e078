"""Tables 4 and 5 as files: markdown, CSV, PNG plots, the dialogues and the configuration.

:func:`write_tables` writes, into one folder, the :data:`FILES` (every one through
``recorder.atomic.atomic_output``, so a failed run leaves what was there):

- ``table4.md`` / ``table4.csv``: recognition (LOOCV) and spatial relations, ours and the
  paper's rows;
- ``table5.md``, ``table5_grounding.csv``, ``table5_architecture.csv``: grounding before
  and after training, and the architecture test per user, ours and the paper's;
- ``table4.png`` / ``table5.png``: P, R and F1 (and the architecture's rates) as bars,
  ours beside the paper's (matplotlib's Agg canvas, no metadata, default style: the same
  bytes on every run);
- ``architecture.jsonl``: every dialogue of the architecture test, turn by turn;
- ``config.json``: the configuration the figures come from.

Nothing holds a timing or a path, so a rerun with the same configuration writes the same
bytes.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path

from annotate.perception_eval import Counts
from annotate.tables import PAPER, TablesResult

__all__ = ["FILES", "architecture_markdown", "table4_markdown", "table5_markdown",
           "write_tables"]

FILES = ("table4.md", "table4.csv", "table4.png", "table5.md", "table5_grounding.csv",
         "table5_architecture.csv", "table5.png", "architecture.jsonl", "config.json")
"""The files :func:`write_tables` writes, in order."""


def _n(count: int, one: str, many: str | None = None) -> str:
    return f"{count} {one if count == 1 else (many or one + 's')}"


def _row(cells: Sequence[object]) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _counts_cells(c: Counts) -> list[object]:
    if not c.total and not c.tp + c.fp:  # nothing measured: no rates
        return [0, 0, 0, "-", "-", "-"]
    return [c.tp, c.fp, c.total, f"{c.precision:.2f}", f"{c.recall:.2f}", f"{c.f1:.2f}"]


def _table(head: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    return [_row(head), _row(["---"] + ["---:"] * (len(head) - 1)), *(_row(r) for r in rows)]


def _paper_counts(rows: Sequence[tuple[object, ...]]) -> list[list[object]]:
    return [[f"paper: {name}", tp, fp, total, f"{p:.2f}", f"{r:.2f}", f"{f:.2f}"]
            for name, tp, fp, total, p, r, f in rows]


def table4_markdown(res: TablesResult) -> str:
    """Table 4: recognition (LOOCV) and spatial relations, with the paper's rows."""
    rec, rel = res.recognition, res.relations
    cfg = res.config
    head = ["TP", "FP", "Total", "P", "R", "F1"]
    lines = [
        "Object recognition: leave-one-out over "
        f"{_n(rec.counts.total, 'learning instance')} of {_n(len(rec.per_object), 'object')} "
        f"(seed {cfg.recognition.seed}). Spatial relations: "
        f"{_n(rel.examples, 'one-relation logical form')} on "
        f"{_n(rel.scenes, 'perceived simulated scene')} (seed {cfg.relations.seed}).",
        "",
        *_table(["Object recognition", *head],
                [["RCO (simulated, LOOCV)", *_counts_cells(rec.counts)],
                 *_paper_counts(PAPER["recognition"])]),
        "",
        *_table(["Spatial relations", *head],
                [["WEG (simulated, perceived)", *_counts_cells(rel.total)],
                 *([f"{name}", *_counts_cells(c)] for name, c in rel.per_relation.items()),
                 *_paper_counts(PAPER["relations"])]),
    ]
    return "\n".join(lines) + "\n"


def architecture_markdown(res: TablesResult) -> list[str]:
    """The architecture rows of Table 5 (ours, then the paper's)."""
    arch = res.architecture
    rows: list[list[object]] = []
    for u in arch.users:
        rows.append([f"{u.name} ({u.style})", u.total_groups, u.correct_groups,
                     f"{u.correct_queries}/{u.total_queries}"])
    cq = sum(u.correct_queries for u in arch.users)
    tq = sum(u.total_queries for u in arch.users)
    rows.append(["all users", arch.total_groups,
                 f"{arch.correct_groups} ({arch.group_rate:.2f})",
                 f"{cq}/{tq} (mean per user {arch.query_rate:.2f})"])
    paper = PAPER["architecture"]
    for name, total, correct, cq_, tq_ in paper:
        rows.append([f"paper: {name}", total, correct, f"{cq_}/{tq_}"])
    pg, pc = sum(r[1] for r in paper), sum(r[2] for r in paper)
    pq, pt = sum(r[3] for r in paper), sum(r[4] for r in paper)
    rows.append(["paper: all users", pg, f"{pc} ({pc / pg:.2f})", f"{pq}/{pt} (mean per user "
                 f"{sum(r[3] / r[4] for r in paper) / len(paper):.2f})"])
    return _table(["Architecture", "Total groups", "Correct groups", "Correct/total queries"],
                  rows)


def table5_markdown(res: TablesResult) -> str:
    """Table 5: grounding before and after training, and the architecture test."""
    g = res.grounding
    s = g.summary
    cfg = res.config
    base_em, trained_em = s.test_exact_match_base, s.test_exact_match
    em_base = f"{base_em.correct}/{base_em.n}" if base_em else "-"
    em_trained = f"{trained_em.correct}/{trained_em.n}" if trained_em else "-"
    paper = [[f"paper: {name}", "", "", "", f"{p:.2f}", f"{r:.2f}", f"{f:.2f}", ""]
             for name, p, r, f in PAPER["grounding"]]
    arch = cfg.architecture
    lines = [
        f"Grounding: {_n(s.test_examples, 'held-out description')} ({g.source}); the "
        f"parser trained on {_n(s.train_examples, 'example')}, "
        f"{_n(cfg.grounding.epochs, 'epoch')}. Architecture: "
        f"{_n(len(arch.users), 'simulated user')}, {_n(arch.dialogues, 'dialogue')} each in "
        f"random scenes of {arch.min_objects}-{arch.max_objects} objects (seed {arch.seed}), "
        f"KB from {arch.kb_source}, the trained parser.",
        "",
        *_table(["Grounding (held-out)", "TP", "FP", "Total", "P", "R", "F1", "Exact match"],
                [["WEG (simulated), seed lexicon", *_counts_cells(g.base), em_base],
                 ["WEG (simulated), trained", *_counts_cells(g.trained), em_trained],
                 *paper]),
        "",
        *architecture_markdown(res),
    ]
    return "\n".join(lines) + "\n"


def _csv(rows: Sequence[Sequence[object]]) -> bytes:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerows(rows)
    return buf.getvalue().encode()


def _counts_csv(c: Counts) -> list[object]:
    return [c.tp, c.fp, c.total, f"{c.precision:.4f}", f"{c.recall:.4f}", f"{c.f1:.4f}"]


def _table4_csv(res: TablesResult) -> bytes:
    rows: list[list[object]] = [["table", "row", "tp", "fp", "total", "precision", "recall",
                                 "f1", "source"]]
    rows.append(["recognition", "RCO", *_counts_csv(res.recognition.counts), "simulated"])
    for name, *values in PAPER["recognition"]:
        rows.append(["recognition", name, *values, "paper"])
    rows.append(["relations", "all", *_counts_csv(res.relations.total), "simulated"])
    for name, c in res.relations.per_relation.items():
        rows.append(["relations", name, *_counts_csv(c), "simulated"])
    for name, *values in PAPER["relations"]:
        rows.append(["relations", name, *values, "paper"])
    return _csv(rows)


def _grounding_csv(res: TablesResult) -> bytes:
    s = res.grounding.summary
    rows: list[list[object]] = [["row", "tp", "fp", "total", "precision", "recall", "f1",
                                 "exact_match_correct", "exact_match_n", "source"]]
    for name, c, em in (("seed lexicon", res.grounding.base, s.test_exact_match_base),
                        ("trained", res.grounding.trained, s.test_exact_match)):
        rows.append([name, *_counts_csv(c), em.correct if em else "", em.n if em else "",
                     "simulated"])
    for name, p, r, f in PAPER["grounding"]:
        rows.append([name, "", "", "", p, r, f, "", "", "paper"])
    return _csv(rows)


def _architecture_csv(res: TablesResult) -> bytes:
    rows: list[list[object]] = [["user", "style", "total_groups", "correct_groups",
                                 "correct_queries", "total_queries", "source"]]
    for u in res.architecture.users:
        rows.append([u.name, u.style, u.total_groups, u.correct_groups, u.correct_queries,
                     u.total_queries, "simulated"])
    for name, total, correct, cq, tq in PAPER["architecture"]:
        rows.append([name, "", total, correct, cq, tq, "paper"])
    return _csv(rows)


def _dialogues(res: TablesResult) -> bytes:
    lines = [json.dumps(d.to_json_dict(), ensure_ascii=False, sort_keys=True)
             for u in res.architecture.users for d in u.dialogues]
    return ("\n".join(lines) + "\n" if lines else "").encode()


def _config(res: TablesResult) -> bytes:
    return (json.dumps(res.config.to_json_dict(), indent=2, ensure_ascii=False) + "\n").encode()


def write_tables(res: TablesResult, out_dir: str | Path) -> list[Path]:
    """Write :data:`FILES` into ``out_dir`` (created if missing); the paths written."""
    from annotate.tables_plot import table4_png, table5_png
    from recorder.atomic import atomic_output

    contents = {
        "table4.md": table4_markdown(res).encode(),
        "table4.csv": _table4_csv(res),
        "table4.png": table4_png(res),
        "table5.md": table5_markdown(res).encode(),
        "table5_grounding.csv": _grounding_csv(res),
        "table5_architecture.csv": _architecture_csv(res),
        "table5.png": table5_png(res),
        "architecture.jsonl": _dialogues(res),
        "config.json": _config(res),
    }
    out = Path(out_dir)
    written = []
    for name in FILES:
        with atomic_output(out / name) as stream:
            stream.write(contents[name])
        written.append(out / name)
    return written
