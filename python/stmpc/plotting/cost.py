"""Fig.-2-style plot: average closed-loop cost against the threshold ``K``.

The points are per-cell summaries (:func:`stmpc.experiments.sweep.summarize_cells` rows:
``K``, ``mean_cost``, ``std_cost``, ``runs``); the band is mean ± one standard deviation across
runs. An optional reference (periodic MPC) is drawn dashed: a curve when given per ``K``, a
horizontal line when given as one number.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from stmpc.plotting.trajectory import new_figure


def _series(points: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows = sorted(points, key=lambda p: p["K"])
    return (np.array([p["K"] for p in rows], dtype=float),
            np.array([p["mean_cost"] for p in rows], dtype=float),
            np.array([p.get("std_cost", 0.0) for p in rows], dtype=float))


def plot_cost_vs_threshold(points: Sequence[Mapping[str, Any]], *,
                           reference: Sequence[Mapping[str, Any]] | float | None = None,
                           label: str = "self-triggered MPC",
                           reference_label: str = "periodic MPC",
                           xlabel: str = "threshold K",
                           ylabel: str = "average cost J", title: str | None = None, ax=None):
    """Mean cost against ``K`` with a ±1 std band; ``reference`` dashed (module docstring).

    Returns the figure.
    """
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    K, mean, std = _series(points)
    runs = sorted({int(p.get("runs", 0)) for p in points})
    suffix = f" ({runs[0]} runs per point)" if len(runs) == 1 and runs[0] else ""
    ax.fill_between(K, mean - std, mean + std, color="#4c72b0", alpha=0.2, lw=0,
                    label="± 1 std across runs")
    ax.plot(K, mean, "o-", color="#4c72b0", ms=4, lw=1.5, label=label + suffix)
    if isinstance(reference, (int, float)):
        ax.axhline(float(reference), color="#c44e52", ls="--", lw=1.2, label=reference_label)
    elif reference is not None:
        rK, rmean, _ = _series(reference)
        ax.plot(rK, rmean, "s--", color="#c44e52", ms=3, lw=1.2, label=reference_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig
