"""Fig.-2-style plot: average closed-loop cost against the threshold ``K``.

The points are per-cell summaries (:func:`stmpc.experiments.sweep.summarize_cells` rows:
``K``, ``mean_cost``, ``std_cost``, ``runs``); each series is drawn as its mean with the spread
across runs, ± one standard deviation: a band for the first series, error bars for the others
(so that coinciding series stay readable). An optional reference (periodic MPC) is drawn dashed: a
curve when given per ``K``, a horizontal line when given as one number.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from stmpc.plotting.trajectory import new_figure

Points = Sequence[Mapping[str, Any]]

_COLOURS = ("#4c72b0", "#dd8452", "#55a868", "#8172b2")


def cost_series(points: Points) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(K, mean_cost, std_cost)`` arrays of shape ``(p,)``, sorted by ``K``."""
    rows = sorted(points, key=lambda p: p["K"])
    return (np.array([p["K"] for p in rows], dtype=float),
            np.array([p["mean_cost"] for p in rows], dtype=float),
            np.array([p.get("std_cost", 0.0) for p in rows], dtype=float))


def plot_cost_vs_threshold(series: Points | Mapping[str, Points], *,
                           reference: Points | float | None = None,
                           reference_label: str = "periodic MPC",
                           xlabel: str = "threshold K", ylabel: str = "average cost J",
                           title: str | None = None, ax=None):
    """Mean cost against ``K`` with its ±1 std spread per series, ``reference`` dashed.

    ``series``: one list of points, or ``{label: points}`` for several. Returns the figure.
    """
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    if not isinstance(series, Mapping):
        series = {"self-triggered MPC": series}
    for k, (label, points) in enumerate(series.items()):
        colour = _COLOURS[k % len(_COLOURS)]
        K, mean, std = cost_series(points)
        if k == 0:
            ax.fill_between(K, mean - std, mean + std, color=colour, alpha=0.18, lw=0)
            ax.plot(K, mean, "o-", color=colour, ms=4, lw=1.5,
                    label=f"{label} (mean, band ± 1 std)")
        else:
            ax.errorbar(K, mean, yerr=std, fmt="s:", color=colour, ms=3.5, lw=1.3,
                        capsize=3, elinewidth=0.9, label=f"{label} (mean, bars ± 1 std)")
    if isinstance(reference, (int, float)):
        ax.axhline(float(reference), color="#c44e52", ls="--", lw=1.2, label=reference_label)
    elif reference is not None:
        rK, rmean, _ = cost_series(reference)
        ax.plot(rK, rmean, "s--", color="#c44e52", ms=3, lw=1.2, label=reference_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig
