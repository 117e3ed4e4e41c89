"""Reproduce Table I of the paper: average trigger interval τ̄ for the drone (DESIGN.md §4).

The eight cells (T_max, K) of the paper, ``--runs`` seeded runs each (default 20), in both
controller modes — the default one (robust first step on, DESIGN.md §3.7) and the paper's
(off) — with the paper's τ̄ and the relative difference, satisfaction rate, mean cost and
infeasibility events per cell and mode. Baselines per K: periodic MPC (observe and re-solve
at every instant; recorded with ``T_max = 1``) and the open-loop plan (solve once at t = 0;
recorded with ``T_max = T``), both with the scenario's robust-first-step setting. The
interval-aware controller (DESIGN.md §3.10) in the same eight cells, for each budget of
``--interval`` (default ``0.3:run``: ε = 0.3 of the run's projected cost, the controller's
default; ``--interval 0.3:run,1.2:plan`` adds ε = 1.2 of Problem 1's optimum, which admits the
two-sample plans of ``T_max = 10``; ``--interval ''`` none): samples per run against the
limit ⌈T/T_max⌉ and mean cost against the default controller's in the same cell.

τ̄ of a cell is the mean over its runs of each run's mean interval between trigger instants
(the last interval ending at T).

Writes ``<out>/table1.csv`` (tidy, one row per cell and controller), ``<out>/table1.md``, the
per-run results database ``<out>/table1_runs.sqlite`` (reused with ``--resume``) and its CSV
export ``<out>/table1_runs.csv``; prints the Markdown table and its own wall time. Example::

    python scripts/run_table1.py --runs 20 --workers 2
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

#: The cells of Table I: (T_max, K, τ̄ reported in the paper).
PAPER_TABLE = (
    (5, 0.3, 5.0), (5, 0.15, 4.08), (5, 0.05, 3.67), (5, 0.001, 3.31),
    (10, 0.3, 6.67), (10, 0.05, 5.58), (10, 0.03, 5.16), (10, 0.001, 4.83),
)

CSV_COLUMNS = ("controller", "robust_first_step", "T_max", "K", "runs", "tau_paper",
               "mean_interval", "diff_pct", "samples", "mean_cost", "std_cost",
               "satisfaction_rate", "infeasible_events", "runs_with_infeasible", "events")

#: The interval-aware controllers of the table by default: (budget ε, basis), DESIGN.md §3.10 —
#: the controller's default budget (one set of columns keeps the script within 2× of its wall
#: time without them; :data:`BOTH_INTERVAL_CONFIGS` is ``--interval 0.3:run,1.2:plan``).
INTERVAL_CONFIGS = ((0.3, "run"),)

#: The default budget and ε = 1.2 of the plan (two samples at ``T_max = 10``).
BOTH_INTERVAL_CONFIGS = ((0.3, "run"), (1.2, "plan"))


def parse_interval(text: str) -> tuple[tuple[float, str], ...]:
    """``"0.1,0.3:run"`` → ``((0.1, "plan"), (0.3, "run"))`` (``""``: none)."""
    out = []
    for item in filter(None, (p.strip() for p in text.split(","))):
        eps, _, basis = item.partition(":")
        out.append((float(eps), basis or "plan"))
    return tuple(out)


def table_sweep(scenario, runs: int, disturbance: str, seed: int = 0,
                interval: Sequence[tuple[float, str]] = INTERVAL_CONFIGS):
    """The :class:`~stmpc.experiments.sweep.Sweep` of Table I, its baselines and the
    interval-aware cells."""
    from stmpc.experiments.grid import Cell, Sweep

    robust = scenario.controller.robust_first_step
    cells = [Cell(K, T_max, "self_triggered", mode, disturbance)
             for mode in (True, False) for T_max, K, _ in PAPER_TABLE]
    cells += [Cell(K, T_max, "self_triggered", True, disturbance, interval_budget=eps,
                   interval_basis=basis)
              for eps, basis in interval for T_max, K, _ in PAPER_TABLE]
    for K in sorted({K for _, K, _ in PAPER_TABLE}):
        cells.append(Cell(K, 1, "periodic", robust, disturbance))
        cells.append(Cell(K, scenario.horizon, "open_loop", robust, disturbance))
    return Sweep(tuple(cells), tuple(range(seed, seed + runs)))


def table_rows(summary: Sequence[Mapping[str, Any]], horizon: int) -> list[dict[str, Any]]:
    """Tidy rows (:data:`CSV_COLUMNS`): the 16 self-triggered cells in Table I order (robust
    first step on, then off), then the baselines by K (periodic, open loop)."""
    from stmpc.io.results_db import parse_events

    index = {(s["mode"], s["robust_first_step"], s["K"], s["T_max"]): s for s in summary}
    rows = []

    def row(s: Mapping[str, Any], tau_paper: float | None, T_max: Any) -> dict[str, Any]:
        diff = (None if tau_paper is None else
                100.0 * (s["mean_interval"] - tau_paper) / tau_paper)
        counts = parse_events(s["events"])
        return {
            "controller": s["mode"], "robust_first_step": s["robust_first_step"],
            "T_max": T_max, "K": s["K"], "runs": s["runs"], "tau_paper": tau_paper,
            "mean_interval": s["mean_interval"], "diff_pct": diff, "samples": s["samples"],
            "mean_cost": s["mean_cost"], "std_cost": s["std_cost"],
            "satisfaction_rate": s["satisfaction_rate"],
            "infeasible_events": int(counts.get("infeasible", 0)),
            "runs_with_infeasible": s["runs_with_infeasible"], "events": s["events"],
        }

    for robust in (True, False):
        for T_max, K, tau in PAPER_TABLE:
            s = index.get(("self_triggered", robust, K, T_max))
            if s is not None:
                rows.append(row(s, tau, T_max))
    for K in sorted({K for _, K, _ in PAPER_TABLE}):
        for mode, T_max in (("periodic", 1), ("open_loop", horizon)):
            for s in summary:
                if s["mode"] == mode and s["K"] == K and s["T_max"] == T_max:
                    rows.append(row(s, None, ""))
    modes = sorted({s["mode"] for s in summary if s["mode"].startswith("interval_aware(")})
    for mode in modes:
        for T_max, K, tau in PAPER_TABLE:
            s = index.get((mode, True, K, T_max))
            if s is not None:
                rows.append(row(s, tau, T_max))
    return rows


def _pct(value: float) -> str:
    return f"{100 * value:.0f}%"


def _signed(value: float | None) -> str:
    return "" if value is None else f"{value:+.1f}%"


def _events(row: Mapping[str, Any]) -> str:
    n, r = row["infeasible_events"], row["runs_with_infeasible"]
    return f"{n} ({r} runs)" if n else "0"


def _other_events(row: Mapping[str, Any]) -> str:
    other = [e for e in row["events"].split(";") if e and not e.startswith("infeasible:")]
    return ", ".join(other) or "-"


def interval_markdown(rows: Sequence[Mapping[str, Any]], horizon: int) -> list[str]:
    """The interval-aware table: per cell, samples per run against ⌈T/T_max⌉ and mean cost
    against the default controller's (robust first step on), for each interval-aware mode."""
    by = {(r["controller"], r["robust_first_step"], r["K"], r["T_max"]): r for r in rows}
    modes = list(dict.fromkeys(r["controller"] for r in rows
                               if r["controller"].startswith("interval_aware(")))
    if not modes:
        return []
    head = " | ".join(f"{m}: samples / cost ratio / satisfied" for m in modes)
    lines = ["", "### Plan for the interval (DESIGN.md §3.10)", "",
             "Samples per run against the limit ⌈T/T_max⌉; cost ratio = mean cost / the "
             "default controller's mean cost in the same cell.", "",
             f"| T_max | K | ⌈T/T_max⌉ | default: samples / cost | {head} |",
             "|---|---|---|---|" + "---|" * len(modes)]
    for T_max, K, _ in PAPER_TABLE:
        base = by.get(("self_triggered", True, K, T_max))
        if base is None:
            continue
        limit = -(-horizon // T_max)
        cells = []
        for mode in modes:
            r = by.get((mode, True, K, T_max))
            cells.append("-" if r is None else
                         f"{r['samples']:.2f} ({100 * (r['samples'] / limit - 1):+.0f}%) / "
                         f"{r['mean_cost'] / base['mean_cost']:.3f} / "
                         f"{_pct(r['satisfaction_rate'])}")
        lines.append(f"| {T_max} | {K:g} | {limit} | {base['samples']:.2f} / "
                     f"{base['mean_cost']:.4f} | " + " | ".join(cells) + " |")
    return lines


def format_markdown(rows: Sequence[Mapping[str, Any]], *, runs: int, disturbance: str,
                    wall_time: float | None = None, workers: int | None = None,
                    cpu_time: float | None = None, horizon: int = 20) -> str:
    """Table I (both controller modes side by side) and the baseline table, in Markdown."""
    by = {(r["controller"], r["robust_first_step"], r["K"], r["T_max"]): r for r in rows}
    lines = [
        f"### Table I — average trigger interval τ̄ (drone, {runs} runs per cell, "
        f"{disturbance} disturbances)",
        "",
        "Robust first step on: the default controller (DESIGN.md §3.7); off: the paper's.",
        "",
        "| T_max | K | τ̄ paper | τ̄ on | Δ on | τ̄ off | Δ off | satisfied on / off "
        "| mean cost on / off | infeasible events on / off | other events on / off |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for T_max, K, tau in PAPER_TABLE:
        on = by.get(("self_triggered", True, K, T_max))
        off = by.get(("self_triggered", False, K, T_max))
        if on is None or off is None:
            continue
        lines.append(
            f"| {T_max} | {K:g} | {tau:.2f} | {on['mean_interval']:.2f} | "
            f"{_signed(on['diff_pct'])} | {off['mean_interval']:.2f} | "
            f"{_signed(off['diff_pct'])} | {_pct(on['satisfaction_rate'])} / "
            f"{_pct(off['satisfaction_rate'])} | {on['mean_cost']:.4f} / "
            f"{off['mean_cost']:.4f} | {_events(on)} / {_events(off)} | "
            f"{_other_events(on)} / {_other_events(off)} |"
        )
    lines += [
        "",
        "### Baselines per K (robust first step as in the scenario)",
        "",
        "| K | periodic: samples | periodic: mean cost | periodic: satisfied | "
        "open loop: samples | open loop: mean cost | open loop: satisfied | "
        "infeasible events periodic / open loop |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for K in sorted({K for _, K, _ in PAPER_TABLE}):
        per = next((r for r in rows if r["controller"] == "periodic" and r["K"] == K), None)
        ol = next((r for r in rows if r["controller"] == "open_loop" and r["K"] == K), None)
        if per is None or ol is None:
            continue
        lines.append(
            f"| {K:g} | {per['samples']:.2f} | {per['mean_cost']:.4f} | "
            f"{_pct(per['satisfaction_rate'])} | {ol['samples']:.2f} | "
            f"{ol['mean_cost']:.4f} | {_pct(ol['satisfaction_rate'])} | "
            f"{_events(per)} / {_events(ol)} |"
        )
    lines += interval_markdown(rows, horizon)
    if wall_time is not None:
        lines += ["", f"Wall time {wall_time:.1f} s"
                  + (f" on {workers} worker processes" if workers else "")
                  + (f", {cpu_time:.1f} s CPU in the workers" if cpu_time is not None else "")
                  + f" (`python scripts/run_table1.py --runs {runs}`)."]
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """``rows`` as CSV with :data:`CSV_COLUMNS` (floats by ``repr``, ``None`` empty)."""
    with open(path, "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(CSV_COLUMNS)
        for row in rows:
            writer.writerow(["" if row[c] is None else row[c] for c in CSV_COLUMNS])


def parser() -> argparse.ArgumentParser:
    """Command-line options (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "drone.toml")
    p.add_argument("--runs", type=int, default=20, help="runs per cell (default 20)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: all cores; 1 = this process)")
    p.add_argument("--disturbance", choices=("uniform", "vertex", "zero"), default="uniform")
    p.add_argument("--interval", type=parse_interval, default=INTERVAL_CONFIGS,
                   help="interval-aware budgets EPS[:plan|run], comma separated (default "
                        "0.3:run; 0.3:run,1.2:plan adds the two-sample budget; '' for none)")
    p.add_argument("--out", type=Path, default=ROOT / "results", help="output folder")
    p.add_argument("--resume", action="store_true",
                   help="keep the runs already in <out>/table1_runs.sqlite (default: start "
                        "afresh)")
    p.add_argument("--cache-dir", type=Path, default=None, help="feasible-set cache folder")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: when stderr is a terminal)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run Table I and write its files; returns the exit code (1 when a run failed)."""
    start = time.perf_counter()
    args = parser().parse_args(argv)
    if args.runs < 1:
        raise SystemExit("--runs must be >= 1")
    from stmpc.experiments.summary import summarize_cells
    from stmpc.experiments.sweep import run_sweep
    from stmpc.io.results_db import ResultsStore, export_csv
    from stmpc.io.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    args.out.mkdir(parents=True, exist_ok=True)
    store = ResultsStore(args.out / "table1_runs.sqlite")
    if not args.resume:
        store.remove()
    sweep = table_sweep(scenario, args.runs, args.disturbance, args.seed, args.interval)
    outcome = run_sweep(scenario, sweep, results=store.path, workers=args.workers,
                        progress=args.progress, cache_dir=args.cache_dir)
    export_csv(store.path, args.out / "table1_runs.csv")
    rows = table_rows(summarize_cells(outcome.records), scenario.horizon)
    wall = time.perf_counter() - start
    workers = args.workers or os.cpu_count()
    text = format_markdown(rows, runs=args.runs, disturbance=args.disturbance, wall_time=wall,
                           workers=workers, cpu_time=outcome.cpu_time,
                           horizon=scenario.horizon)
    write_csv(args.out / "table1.csv", rows)
    (args.out / "table1.md").write_text(text, encoding="utf-8")
    print(text)
    print(f"{len(sweep)} runs ({outcome.computed} simulated, {outcome.resumed} resumed, "
          f"{len(outcome.failures)} failed); sweep {outcome.wall_time:.2f} s "
          f"({outcome.cpu_time:.2f} s CPU in the workers); wall time {wall:.2f} s; "
          f"wrote {args.out / 'table1.csv'} and {args.out / 'table1.md'}")
    for failure in outcome.failures:
        print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
    return 1 if outcome.failures else 0


if __name__ == "__main__":
    sys.exit(main())
