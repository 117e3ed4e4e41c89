"""Fig.-1-style plot: the first state against time, the task's regions, the trigger instants.

Works for any scenario: the regions drawn are those of :func:`~stmpc.plotting.regions.region_boxes`
(named intervals on the first state over the windows of the sub-formulae that use them).
Figures are built on :class:`matplotlib.figure.Figure` directly (the Agg canvas, no pyplot, no
global state), so they render headless.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from stmpc.plotting.regions import region_boxes

#: Size readable in a README (inches) and resolution of saved figures.
FIGSIZE = (6.4, 4.0)
DPI = 150


def run_arrays(run: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(states (T+1, n), trigger_times (k,))`` of a run: a
    :class:`~stmpc.control.results.RunResult` or its dictionary form (``to_dict``)."""
    if isinstance(run, Mapping):
        states, triggers = run["states"], run["trigger_times"]
    else:
        states, triggers = run.states, run.trigger_times
    states = np.asarray(states, dtype=float)
    return states.reshape(states.shape[0], -1), np.asarray(triggers, dtype=int)


def region_label(name: str) -> str:
    """``"A3_1"`` → ``"$A3_{1}$"`` (mathtext subscript); names without ``_`` unchanged."""
    if "_" not in name:
        return name
    base, sub = name.split("_", 1)
    return f"${base}_{{{sub}}}$"


def new_figure(figsize: tuple[float, float] = FIGSIZE):
    """A :class:`matplotlib.figure.Figure` (Agg canvas) with one axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    return fig, fig.add_subplot()


def plot_trajectories(scenario, runs: Sequence[Any], labels: Sequence[str] | None = None, *,
                      ylabel: str | None = None, xlabel: str = "time step t",
                      title: str | None = None, ax=None):
    """Plot ``x_1`` against ``t = 0..T`` for each run, with dots at its trigger instants, over
    the scenario's regions drawn as coloured boxes (one colour and legend entry each).

    ``runs``: RunResults or their dictionaries; ``labels``: one legend entry per run (default
    ``"run <seed>: <k> samples (dots)"``); ``ylabel`` defaults to the first state's name.
    Returns the figure.
    """
    from matplotlib.patches import Rectangle

    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    trajectories = [run_arrays(r) for r in runs]
    if labels is None:
        labels = [
            f"run {r['seed'] if isinstance(r, Mapping) else r.seed}: {len(tr)} samples (dots)"
            for r, (_, tr) in zip(runs, trajectories, strict=True)
        ]
    boxes = region_boxes(scenario)
    values = [s[:, 0] for s, _ in trajectories]
    finite = [v for b in boxes for v in (b.lower, b.upper) if np.isfinite(v)]
    data = np.concatenate(values + [np.asarray(finite, dtype=float)])
    low, high = (float(data.min()), float(data.max())) if data.size else (0.0, 1.0)
    pad = 0.06 * max(high - low, 1.0)
    low, high = low - pad, high + pad
    region_colours = ("#4c72b0", "#55a868", "#c44e52", "#8172b2", "#ccb974", "#64b5cd")
    for k, box in enumerate(boxes):
        colour = region_colours[k % len(region_colours)]
        bottom, top = max(box.lower, low), min(box.upper, high)
        for j, (a, b) in enumerate(box.windows):
            ax.add_patch(Rectangle((a, bottom), max(b - a, 0.15), top - bottom,
                                   facecolor=colour, edgecolor=colour, alpha=0.18, lw=1.0,
                                   label=region_label(box.name) if j == 0 else None,
                                   zorder=1))
            ax.text(a + 0.15, top - 0.02 * (high - low), region_label(box.name),
                    color=colour, fontsize=8, va="top", ha="left", zorder=2)
    line_colours = ("#1f1f1f", "#dd8452", "#2a9d8f", "#9467bd", "#8c564b")
    T = scenario.horizon
    for k, ((states, triggers), label) in enumerate(zip(trajectories, labels, strict=True)):
        colour = line_colours[k % len(line_colours)]
        t = np.arange(states.shape[0])
        ax.plot(t, states[:, 0], "-o", markevery=[int(k) for k in triggers], color=colour,
                lw=1.4, ms=5, label=label, zorder=3)
    ax.set_xlim(-0.5, T + 0.5)
    ax.set_ylim(low, high)
    ax.set_xticks(range(0, T + 1, 2 if T <= 30 else max(1, T // 10)))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel or scenario.state_names[0])
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3, zorder=0)
    ax.legend(fontsize=7, loc="best", ncol=2, framealpha=0.85)
    return fig
