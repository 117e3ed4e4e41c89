"""Samples per run against mean cost, one curve per controller, from a sweep over K (DESIGN.md
§3.10): the paper's controller (no robust first step), the default one (robust first step),
the interval-aware one at each budget ε of ``--eps`` (default 0.05, 0.1, 0.3) relative to
Problem 1's optimum (``plan``, dashed) and to the run's projected cost (``run``, solid), and
periodic MPC (one sample per instant). Each curve joins its points in order of K; the labels
give K on the default controller's curve.

Writes ``<out>/pareto_<scenario>.png`` and ``<out>/pareto_<scenario>.csv`` (one row per point)
and prints the points and the wall time. Examples::

    python scripts/run_pareto.py --scenario drone --runs 20
    python scripts/run_pareto.py --scenario planar --runs 10 --K 0.05,0.15,0.3
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The K grid of each packaged scenario (the planar one: K = 0.001 is left out, where the
#: default controller's belief prediction fails in the Python backend).
DEFAULT_K = {"drone": (0.001, 0.05, 0.15, 0.3, 0.5), "planar": (0.05, 0.15, 0.3)}
POINT_COLUMNS = ("controller", "K", "T_max", "runs", "samples", "mean_cost", "std_cost",
                 "satisfaction_rate", "events")


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(",") if v.strip())


def parser() -> argparse.ArgumentParser:
    """Command-line options (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="drone", help="packaged scenario or file (drone)")
    p.add_argument("--K", type=_floats, default=None, help="thresholds, comma separated")
    p.add_argument("--T-max", type=int, default=None, dest="T_max",
                   help="largest trigger interval (default: the scenario's)")
    p.add_argument("--eps", type=_floats, default=(0.05, 0.1, 0.3),
                   help="interval budgets, comma separated (default 0.05,0.1,0.3)")
    p.add_argument("--runs", type=int, default=20, help="runs per point (default 20)")
    p.add_argument("--disturbance", default=None, help="default: the scenario's")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", type=Path, default=ROOT / "results", help="output folder")
    p.add_argument("--cache-dir", type=Path, default=None)
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None)
    return p


def controllers(eps: Sequence[float]) -> list[tuple[str, dict]]:
    """``(label, Cell keyword arguments)`` of every curve, in drawing order."""
    out = [("paper (no robust first step)", {"robust_first_step": False}),
           ("robust first step (default)", {})]
    for basis in ("plan", "run"):
        for e in eps:
            out.append((f"interval-aware, ε = {e:g} ({basis})",
                        {"interval_budget": e, "interval_basis": basis}))
    out.append(("periodic MPC", {"mode": "periodic"}))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Sweep, summarise, plot; returns the exit code (1 when a run failed)."""
    start = time.perf_counter()
    args = parser().parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from stmpc import load_problem
    from stmpc.experiments.grid import Cell, Sweep
    from stmpc.experiments.summary import summarize_cells
    from stmpc.experiments.sweep import run_sweep

    scenario = load_problem(args.scenario)
    T_max = args.T_max or scenario.controller.T_max
    Ks = args.K or DEFAULT_K.get(scenario.name, (0.05, 0.15, 0.3))
    dist = args.disturbance or scenario.simulation.disturbance
    curves = controllers(args.eps)
    cells: dict[str, list[Cell]] = {}
    for label, kw in curves:
        mode = kw.get("mode", "self_triggered")
        cells[label] = [Cell(K, 1 if mode == "periodic" else T_max, disturbance=dist,
                             **kw) for K in Ks]
    sweep = Sweep(tuple(c for cs in cells.values() for c in cs), tuple(range(args.runs)))
    outcome = run_sweep(scenario, sweep, workers=args.workers, progress=args.progress,
                        cache_dir=args.cache_dir)
    for failure in outcome.failures:
        print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
    summary = {(s["mode"], s["robust_first_step"], s["K"], s["T_max"]): s
               for s in summarize_cells(outcome.records)}
    rows = []
    fig, ax = plt.subplots(figsize=(9.0, 4.6), dpi=150)
    markers = "os^vD<>ph*"
    for n, (label, _) in enumerate(curves):
        points = [summary.get((c.key_mode, c.robust_first_step, c.K, c.T_max)) for c in
                  cells[label]]
        points = [p for p in points if p is not None]
        for p in points:
            rows.append({"controller": label, **{k: p[k] for k in POINT_COLUMNS[1:]}})
        if not points:
            continue
        plan_basis = "(plan)" in label
        ax.plot([p["samples"] for p in points], [p["mean_cost"] for p in points],
                "--" if plan_basis else "-", marker=markers[n % len(markers)], label=label,
                alpha=0.6 if plan_basis else 0.9, lw=0.9 if plan_basis else 1.5,
                markersize=4 if plan_basis else 6)
        if label.startswith("robust first step"):
            for p in points:
                ax.annotate(f"K={p['K']:g}", (p["samples"], p["mean_cost"]), fontsize=7,
                            textcoords="offset points", xytext=(4, 4))
    limit = -(-scenario.horizon // T_max)
    ax.axvline(limit, color="grey", lw=0.8, ls=":")
    ax.text(limit, ax.get_ylim()[1], f" ⌈T/T_max⌉ = {limit}", fontsize=7, va="top")
    ax.set_xscale("log")
    ticks = sorted({limit, scenario.horizon, *range(limit, 2 * limit + 3)})
    ax.set_xticks(ticks, [str(v) for v in ticks])
    ax.minorticks_off()
    ax.set_xlabel("samples per run (log scale)")
    ax.set_ylabel("mean cost per run")
    ax.set_title(f"{scenario.name}: measurements against cost, T_max = {T_max}, "
                 f"{args.runs} runs a point, {dist} disturbances", fontsize=9)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    png = args.out / f"pareto_{scenario.name}.png"
    fig.savefig(png)
    with open(args.out / f"pareto_{scenario.name}.csv", "w", encoding="utf-8",
              newline="") as handle:
        writer = csv.DictWriter(handle, POINT_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    for r in rows:
        print(f"{r['controller']:<36} K = {r['K']:<6g} samples {r['samples']:.2f}  cost "
              f"{r['mean_cost']:.4f}  satisfied {100 * r['satisfaction_rate']:.0f}%")
    print(f"wrote {png}; {len(sweep)} runs, {outcome.cpu_time:.1f} s CPU in the workers, wall "
          f"time {time.perf_counter() - start:.1f} s")
    return 1 if outcome.failures else 0


if __name__ == "__main__":
    sys.exit(main())
