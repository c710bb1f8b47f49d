"""Figures: the paper's Fig. 6 view of one run (trajectories, predicted paths in yellow,
corrected paths in green). Matplotlib with the Agg backend, PNG output."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .core.world import RunTrace

__all__ = ["plot_run"]


def plot_run(trace: RunTrace, path: str | Path, *, title: str = "", radius: float = 2.0,
             every: int = 1) -> Path:
    """Draw one run: ego (blue) and others (red) with their safety circles at each sample,
    the others' predicted paths of each tick (yellow, the predictor's a+) and corrected
    paths (green, the corrector's a_hat)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, ax = plt.subplots(figsize=(5.5, 7.5), dpi=90)
    colours = ["tab:blue", "tab:red", "tab:purple", "tab:orange", "tab:brown", "tab:olive"]
    for k, dec in enumerate(trace.decisions):
        if k % every:
            continue
        for name, pred, colour in (("predicted", dec.prediction, "gold"),
                                   ("corrected", dec.corrected, "limegreen")):
            for j in range(1, len(pred.ids)):
                start = trace.positions[k, j]
                line = np.vstack([start, pred.positions[:, j]])
                ax.plot(line[:, 0], line[:, 1], color=colour, lw=1.0, alpha=0.8,
                        label=name if (k == 0 and j == 1) else None, zorder=1)
    for j, aid in enumerate(trace.ids):
        col = colours[j % len(colours)]
        p = trace.positions[:, j]
        ax.plot(p[:, 0], p[:, 1], "o", color=col, ms=3, label=aid, zorder=3)
        for q in p[::every]:
            ax.add_patch(plt.Circle(q, radius, fill=False, ls=":", color=col, lw=0.6))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="best", fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
