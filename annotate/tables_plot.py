"""The PNG plots of Tables 4 and 5: our figures as bars beside the paper's.

Drawn with matplotlib's Agg canvas on a :class:`matplotlib.figure.Figure` (no pyplot, so
no global figure state), in matplotlib's default style (whatever the caller's rcParams),
saved without metadata: the same result gives the same bytes.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

from annotate.perception_eval import Counts
from annotate.tables import PAPER, TablesResult

__all__ = ["bar_panels", "table4_png", "table5_png"]

_OURS = "#3b6ea8"
_PAPER = "#c8c8c8"

Group = tuple[str, Sequence[tuple[str, float, str]]]
"""One group of bars: its label and its bars ``(legend label, value in [0, 1], colour)``."""


def bar_panels(panels: Sequence[tuple[str, Sequence[Group]]], width_in: float = 9.0,
               height_in: float = 3.6) -> bytes:
    """A PNG of side-by-side panels of grouped bars (values in [0, 1], printed on top)."""
    import matplotlib.style
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    with matplotlib.style.context("default"):
        fig = Figure(figsize=(width_in, height_in), dpi=100)
        FigureCanvasAgg(fig)
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        for ax, (title, groups) in zip(axes, panels, strict=True):
            legend: dict[str, str] = {}
            for g, (_label, bars) in enumerate(groups):
                n = max(1, len(bars))
                w = 0.8 / n
                for b, (name, value, colour) in enumerate(bars):
                    x = g - 0.4 + w * (b + 0.5)
                    ax.bar(x, value, w * 0.92, color=colour, edgecolor="black", linewidth=0.5)
                    ax.text(x, value + 0.02, f"{value:.2f}", ha="center", va="bottom",
                            fontsize=6.5, rotation=90)
                    legend.setdefault(name, colour)
            ax.set_xticks(range(len(groups)), [label for label, _ in groups], fontsize=8)
            ax.set_ylim(0.0, 1.25)
            ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
            ax.set_title(title, fontsize=9)
            ax.grid(axis="y", linewidth=0.3)
            ax.set_axisbelow(True)
            handles = [Patch(facecolor=c, edgecolor="black", label=n)
                       for n, c in legend.items()]
            ax.legend(handles=handles, fontsize=7, loc="upper right", ncols=2)
        fig.subplots_adjust(left=0.06, right=0.98, bottom=0.1, top=0.9, wspace=0.15)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def _prf(c: Counts) -> tuple[float, float, float] | None:
    if not c.total and not c.tp + c.fp:
        return None
    return c.precision, c.recall, c.f1


def _groups(ours: tuple[str, Sequence[float] | None],
            *others: tuple[str, Sequence[float] | None, str]) -> list[Group]:
    """P, R and F1 groups of the series that were measured (``None``: not measured)."""
    name, values = ours
    series = [(n, v, c) for n, v, c in [(name, values, _OURS), *others] if v is not None]
    return [(metric, [(label, float(vals[i]), colour) for label, vals, colour in series])
            for i, metric in enumerate(("P", "R", "F1"))]


def table4_png(res: TablesResult) -> bytes:
    """Recognition and relations: P, R, F1, ours beside the paper's."""
    rco = PAPER["recognition"][0]
    weg = PAPER["relations"][0]
    return bar_panels([
        ("Table 4: object recognition (LOOCV)",
         _groups(("simulated RCO", _prf(res.recognition.counts)),
                 ("paper RCO", rco[4:7], _PAPER))),
        ("Table 4: spatial relations",
         _groups(("simulated, perceived", _prf(res.relations.total)),
                 ("paper WEG", weg[4:7], _PAPER))),
    ])


def table5_png(res: TablesResult) -> bytes:
    """Grounding before/after training and the architecture test, beside the paper's."""
    paper_g = PAPER["grounding"][0]
    arch = res.architecture
    groups: list[Group] = []
    for u, paper in zip(arch.users, [*PAPER["architecture"], *([None] * len(arch.users))],
                        strict=False):
        bars = [("correct groups", u.correct_groups / u.total_groups if u.total_groups
                 else 0.0, _OURS),
                ("correct queries", u.correct_queries / u.total_queries if u.total_queries
                 else 0.0, "#7fb0de")]
        if paper is not None:
            bars += [("paper groups", paper[2] / paper[1], _PAPER),
                     ("paper queries", paper[3] / paper[4], "#e6e6e6")]
        groups.append((u.name, bars))
    return bar_panels([
        ("Table 5: grounding (held-out)",
         _groups(("trained", _prf(res.grounding.trained)),
                 ("seed lexicon", _prf(res.grounding.base), "#a8c8e8"),
                 ("paper WEG", paper_g[1:4], _PAPER))),
        ("Table 5: architecture test", groups),
    ], width_in=10.0)
