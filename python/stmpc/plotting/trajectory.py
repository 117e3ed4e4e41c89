"""Fig.-1-style plots: states and inputs against time, the task's regions, the trigger instants.

Works for any scenario: one panel per chosen state (default the first), each over the regions
of :func:`~stmpc.plotting.regions.region_boxes` on that state (named intervals over the windows
of the sub-formulae that use them), and optionally one panel per input (the applied inputs as a
staircase, the bounds of a box ``U`` dashed). Trigger instants are dots on every panel. Runs keep
distinct colours however many there are (:func:`run_colours`), and every legend entry appears
once: the runs in the first panel's legend, each region in the legend of its panel.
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
#: Height (inches) of each further panel of a multi-panel figure.
PANEL_HEIGHT = 2.4
#: The first colours of runs; more runs take tab10, then evenly spaced turbo colours.
LINE_COLOURS = ("#1f1f1f", "#dd8452", "#2a9d8f", "#9467bd", "#8c564b")
#: Legends with more entries than this go beside their panel.
LEGEND_INSIDE = 9
REGION_COLOURS = ("#4c72b0", "#55a868", "#c44e52", "#8172b2", "#ccb974", "#64b5cd")


def run_arrays(run: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(states (T+1, n), trigger_times (k,))`` of a run: a
    :class:`~stmpc.control.results.RunResult` or its dictionary form (``to_dict``)."""
    if isinstance(run, Mapping):
        states, triggers = run["states"], run["trigger_times"]
    else:
        states, triggers = run.states, run.trigger_times
    states = np.asarray(states, dtype=float)
    return states.reshape(states.shape[0], -1), np.asarray(triggers, dtype=int)


def run_inputs(run: Any) -> np.ndarray:
    """The applied inputs ``(T, m)`` of a run (RunResult or dictionary)."""
    inputs = np.asarray(run["inputs"] if isinstance(run, Mapping) else run.inputs, dtype=float)
    return inputs.reshape(inputs.shape[0], -1)


def run_colours(count: int) -> list[str]:
    """``count`` distinct colours (hex): :data:`LINE_COLOURS` for up to five runs, the tab10
    palette for up to ten, evenly spaced colours of the turbo map beyond."""
    if count <= len(LINE_COLOURS):
        return list(LINE_COLOURS[:count])
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    if count <= 10:
        return [to_hex(colormaps["tab10"](i)) for i in range(count)]
    return [to_hex(colormaps["turbo"](x)) for x in np.linspace(0.04, 0.96, count)]


def region_label(name: str) -> str:
    """``"A3_1"`` → ``"$A3_{1}$"`` (mathtext subscript); names without ``_`` unchanged."""
    if "_" not in name:
        return name
    base, sub = name.split("_", 1)
    return f"${base}_{{{sub}}}$"


def axis_label(name: str, units: Mapping[str, str] | None) -> str:
    """``"z [m]"`` when ``units`` gives ``name`` a unit, else ``"z"``."""
    unit = (units or {}).get(name)
    return f"{name} [{unit}]" if unit else name


def new_figure(figsize: tuple[float, float] = FIGSIZE):
    """A :class:`matplotlib.figure.Figure` (Agg canvas) with one axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    return fig, fig.add_subplot()


def _panels(count: int):
    from matplotlib.figure import Figure

    height = FIGSIZE[1] + PANEL_HEIGHT * (count - 1) * 0.85
    fig = Figure(figsize=(FIGSIZE[0], height), dpi=DPI, layout="constrained")
    axes = fig.subplots(count, 1, sharex=True, squeeze=False)[:, 0]
    return fig, list(axes)


def plot_trajectories(scenario, runs: Sequence[Any], labels: Sequence[str] | None = None, *,
                      states: Sequence[str] | None = None, inputs: bool = False,
                      units: Mapping[str, str] | None = None, ylabel: str | None = None,
                      xlabel: str = "time step t", title: str | None = None, ax=None):
    """Plot each chosen state against ``t = 0..T`` for each run, with dots at its trigger
    instants, over the scenario's regions on that state drawn as coloured boxes; with
    ``inputs=True`` also one panel per input.

    ``runs``: RunResults or their dictionaries; ``labels``: one legend entry per run (default
    ``"run <seed>: <k> samples (dots)"``); ``states``: state names, one panel each (default the
    first state); ``units``: ``{name: unit}`` for the axis labels; ``ylabel`` replaces the label
    of the first panel. ``ax`` (a single panel only) draws into existing axes.
    Returns the figure.
    """
    names = list(scenario.state_names)
    chosen = list(states) if states else [names[0]]
    unknown = [s for s in chosen if s not in names]
    if unknown:
        raise ValueError(f"unknown state {unknown[0]!r} (states: {', '.join(names)})")
    input_names = list(scenario.system.input_names) if inputs else []
    count = len(chosen) + len(input_names)
    if ax is not None:
        if count != 1:
            raise ValueError("ax draws a single panel: choose one state and no inputs")
        fig, axes = ax.figure, [ax]
    elif count == 1:
        fig, single = new_figure()
        axes = [single]
    else:
        fig, axes = _panels(count)
    trajectories = [run_arrays(r) for r in runs]
    if labels is None:
        labels = [
            f"run {r['seed'] if isinstance(r, Mapping) else r.seed}: {len(tr)} samples (dots)"
            for r, (_, tr) in zip(runs, trajectories, strict=True)
        ]
    colours = run_colours(len(runs))
    for j, name in enumerate(chosen):
        label = ylabel if (j == 0 and ylabel) else axis_label(name, units)
        _state_panel(axes[j], scenario, names.index(name), trajectories, labels, colours, label,
                     with_runs=j == 0)
    for j, name in enumerate(input_names):
        _input_panel(axes[len(chosen) + j], scenario, j, runs, trajectories, colours,
                     axis_label(name, units))
    T = scenario.horizon
    for axis in axes:
        axis.set_xlim(-0.5, T + 0.5)
        axis.set_xticks(range(0, T + 1, 2 if T <= 30 else max(1, T // 10)))
        axis.grid(True, alpha=0.3, zorder=0)
    axes[-1].set_xlabel(xlabel)
    if title:
        (axes[0].set_title if count == 1 else fig.suptitle)(title, fontsize=10)
    return fig


def _state_panel(ax, scenario, index: int, trajectories, labels, colours, ylabel: str,
                 with_runs: bool) -> None:
    from matplotlib.patches import Rectangle

    boxes = region_boxes(scenario, index)
    values = [s[:, index] for s, _ in trajectories]
    finite = [v for b in boxes for v in (b.lower, b.upper) if np.isfinite(v)]
    data = np.concatenate(values + [np.asarray(finite, dtype=float)])
    low, high = (float(data.min()), float(data.max())) if data.size else (0.0, 1.0)
    pad = 0.06 * max(high - low, 1.0)
    low, high = low - pad, high + pad
    for k, box in enumerate(boxes):
        colour = REGION_COLOURS[k % len(REGION_COLOURS)]
        bottom, top = max(box.lower, low), min(box.upper, high)
        for j, (a, b) in enumerate(box.windows):
            ax.add_patch(Rectangle((a, bottom), max(b - a, 0.15), top - bottom,
                                   facecolor=colour, edgecolor=colour, alpha=0.18, lw=1.0,
                                   label=region_label(box.name) if j == 0 else None,
                                   zorder=1))
            ax.text(a + 0.15, top - 0.02 * (high - low), region_label(box.name),
                    color=colour, fontsize=8, va="top", ha="left", zorder=2)
    for (states, triggers), label, colour in zip(trajectories, labels, colours, strict=True):
        t = np.arange(states.shape[0])
        ax.plot(t, states[:, index], "-o", markevery=[int(k) for k in triggers], color=colour,
                lw=1.4, ms=5, label=label if with_runs else None, zorder=3)
    ax.set_ylim(low, high)
    ax.set_ylabel(ylabel)
    _legend(ax)


def _input_panel(ax, scenario, index: int, runs, trajectories, colours, ylabel: str) -> None:
    from stmpc.geometry.ops import box_bounds

    for run, (_, triggers), colour in zip(runs, trajectories, colours, strict=True):
        u = run_inputs(run)[:, index]
        t = np.arange(u.size + 1)
        ax.step(t, np.append(u, u[-1:]), where="post", color=colour, lw=1.3, zorder=3)
        picks = [int(k) for k in triggers if k < u.size]
        ax.plot(picks, u[picks], "o", color=colour, ms=4, zorder=4)
    bounds = box_bounds(scenario.U)
    if bounds is not None:
        for k, value in enumerate((bounds[0][index], bounds[1][index])):
            ax.axhline(value, color="#777777", ls="--", lw=0.9, zorder=2,
                       label="bounds of U" if k == 0 else None)
    ax.set_ylabel(ylabel)
    _legend(ax)


def _legend(ax) -> None:
    """The legend of ``ax`` with every label once (none when nothing is labelled)."""
    handles, labels = ax.get_legend_handles_labels()
    seen: dict[str, Any] = {}
    for handle, label in zip(handles, labels, strict=True):
        seen.setdefault(label, handle)
    if len(seen) > LEGEND_INSIDE:  # many runs: beside the panel, not over the data
        ax.figure.legend(list(seen.values()), list(seen), fontsize=7,
                         loc="outside right upper", framealpha=0.85)
    elif seen:
        ax.legend(list(seen.values()), list(seen), fontsize=7, loc="best", ncol=2,
                  framealpha=0.85)
