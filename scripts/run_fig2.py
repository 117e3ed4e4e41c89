"""Reproduce Fig. 2 of the paper: average cost against the threshold K, T_max = 5 (drone).

``--points`` values of K evenly spaced over ``[0, --K-max]`` (default 11 over [0, 0.5]),
``--runs`` runs a point (default 20), self-triggered in both controller modes (robust first
step on, the default, and off, the paper's), with the spread across runs as a ±1 std band, and
periodic MPC (re-solve at every instant, the scenario's robust-first-step setting) at the same
K as the dashed reference.

Writes ``<out>/fig2.png`` (6.4 × 4 in, 150 dpi), ``<out>/fig2.csv`` (the points), the per-run
results database ``<out>/fig2_runs.sqlite`` (reused with ``--resume``) and its CSV export
``<out>/fig2_runs.csv``, and prints the wall time. Example::

    python scripts/run_fig2.py --runs 20
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

POINT_COLUMNS = ("mode", "robust_first_step", "K", "T_max", "runs", "mean_cost", "std_cost",
                 "mean_interval", "samples", "satisfaction_rate", "events")


def thresholds(points: int, K_max: float) -> list[float]:
    """``points`` values evenly spaced over ``[0, K_max]``, rounded to 10 decimals (so 0.15 is
    0.15, not 0.15000000000000002)."""
    return [round(float(k), 10) for k in np.linspace(0.0, K_max, points)]


def parser() -> argparse.ArgumentParser:
    """Command-line options (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "drone.toml")
    p.add_argument("--runs", type=int, default=20, help="runs per point (default 20)")
    p.add_argument("--points", type=int, default=11, help="values of K (default 11)")
    p.add_argument("--K-max", type=float, default=0.5, dest="K_max")
    p.add_argument("--T-max", type=int, default=5, dest="T_max")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--modes", choices=("both", "on", "off"), default="both",
                   help="robust first step of the self-triggered curves (default both)")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", type=Path, default=ROOT / "results", help="output folder")
    p.add_argument("--resume", action="store_true",
                   help="keep the runs already in <out>/fig2_runs.sqlite (default: start "
                        "afresh)")
    p.add_argument("--cache-dir", type=Path, default=None)
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Sweep, summarise, plot; returns the exit code (1 when a run failed)."""
    start = time.perf_counter()
    args = parser().parse_args(argv)
    if args.runs < 1 or args.points < 2:
        raise SystemExit("need --runs >= 1 and --points >= 2")
    from stmpc.experiments.grid import Cell, Sweep
    from stmpc.experiments.summary import summarize_cells
    from stmpc.experiments.sweep import run_sweep
    from stmpc.io.results_db import ResultsStore, export_csv
    from stmpc.io.scenario_file import load_scenario
    from stmpc.plotting import plot_cost_vs_threshold

    scenario = load_scenario(args.scenario)
    dist = scenario.simulation.disturbance
    robust_modes = {"both": (True, False), "on": (True,), "off": (False,)}[args.modes]
    grid = thresholds(args.points, args.K_max)
    cells = [Cell(K, args.T_max, "self_triggered", robust, dist)
             for robust in robust_modes for K in grid]
    periodic_robust = scenario.controller.robust_first_step
    cells += [Cell(K, 1, "periodic", periodic_robust, dist) for K in grid]
    sweep = Sweep(tuple(cells), tuple(range(args.seed, args.seed + args.runs)))
    args.out.mkdir(parents=True, exist_ok=True)
    store = ResultsStore(args.out / "fig2_runs.sqlite")
    if not args.resume:
        store.remove()
    outcome = run_sweep(scenario, sweep, results=store.path, workers=args.workers,
                        progress=args.progress, cache_dir=args.cache_dir)
    export_csv(store.path, args.out / "fig2_runs.csv")
    for failure in outcome.failures:
        print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
    summary = summarize_cells(outcome.records)
    series = {}
    for robust in robust_modes:
        label = ("self-triggered, robust first step " + ("on" if robust else "off (paper)"))
        series[label] = [s for s in summary
                         if s["mode"] == "self_triggered" and s["robust_first_step"] == robust]
    periodic = [s for s in summary if s["mode"] == "periodic"]
    fig = plot_cost_vs_threshold(
        series, reference=periodic,
        reference_label=f"periodic MPC (robust first step {'on' if periodic_robust else 'off'})",
        xlabel="threshold K [m]", ylabel=r"average cost $J = \Sigma_t\, u_t^2$",
        title=f"Average cost vs K, T_max = {args.T_max}, {args.runs} runs a point")
    fig.savefig(args.out / "fig2.png")
    with open(args.out / "fig2.csv", "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(POINT_COLUMNS)
        for s in summary:
            writer.writerow([s[c] for c in POINT_COLUMNS])
    for s in summary:
        print(f"{s['mode']:>14} robust {'on ' if s['robust_first_step'] else 'off'} "
              f"K = {s['K']:<6g} cost {s['mean_cost']:.4f} ± {s['std_cost']:.4f}  "
              f"τ̄ {s['mean_interval']:.2f}  satisfied {100 * s['satisfaction_rate']:.0f}%"
              + (f"  events {s['events']}" if s["events"] else ""))
    print(f"wrote {args.out / 'fig2.png'} and {args.out / 'fig2.csv'}; {len(sweep)} runs "
          f"({outcome.computed} simulated, {outcome.resumed} resumed); "
          f"{outcome.cpu_time:.2f} s CPU in the workers; "
          f"wall time {time.perf_counter() - start:.2f} s")
    return 1 if outcome.failures else 0


if __name__ == "__main__":
    sys.exit(main())
