"""A deterministic PNG of learning curves (:func:`annotate.curves.learning_curve`).

matplotlib's Agg backend with a fixed size, DPI, font and no metadata (no date, no
software version), so that the same points give the same bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from annotate.curves import CurvePoint

__all__ = ["plot_curves"]


def plot_curves(points: Sequence[CurvePoint], path: str | Path) -> None:
    """Exact match and grounding accuracy of the held-out part against the training
    size (log scale), one line pair per seed; written through a temporary file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from recorder.atomic import atomic_output

    plt.rcParams.update({"font.family": "DejaVu Sans", "font.size": 9,
                         "svg.hashsalt": "kejia", "path.simplify": False})
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=100)
    seeds = list(dict.fromkeys(p.seed for p in points))
    for seed, color in zip(seeds, ("tab:blue", "tab:orange", "tab:green", "tab:red"),
                           strict=False):
        mine = sorted((p for p in points if p.seed == seed), key=lambda p: p.size)
        xs = [p.size for p in mine]
        ax.plot(xs, [p.evaluation.exact_match for p in mine], "o-", color=color,
                label=f"{seed} seed: exact match")
        ax.plot(xs, [p.evaluation.grounded / p.evaluation.n if p.evaluation.n else 0.0
                     for p in mine], "s--", color=color,
                label=f"{seed} seed: grounding accuracy")
    ax.set_xscale("log")
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel("training examples")
    ax.set_ylabel("held-out accuracy")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    with atomic_output(Path(path)) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})
    plt.close(fig)
