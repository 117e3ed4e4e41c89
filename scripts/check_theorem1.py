"""Theorem 1 in practice: closed-loop runs of the drone and the planar scenario in both modes.

For every scenario (``--scenario``, default the drone and the planar double integrator), every
cell of K × T_max × disturbance model (uniform, vertex and adversarial, DESIGN.md §4) and both
controller modes — the default with the robust first step (DESIGN.md §3.7) and the paper's
controller (``--paper``) — seeded runs are simulated and counted (``--runs`` seeds for uniform
and vertex; the adversarial model is deterministic, so one run a cell):

* ``satisfied``: robustness of the whole task on the realised trajectory ≥ 0 (recomputed from
  the states by :func:`stmpc.semantics.robustness.task_robustness`); ``min ρ`` the smallest;
* ``infeasible``: runs in which Problem 1 was infeasible at ``K`` at some trigger (DESIGN.md
  §3.3); with the robust first step they are relaxed keeping the step (``relaxed_margin`` /
  ``deepest_step`` events);
* ``unsafe step``: runs in which the belief one step ahead was outside the feasible sets and
  the planned input was applied anyway (τ = 1 is the floor);
* ``lost``: runs with an event that means the guarantee was given up — ``unsafe_first_step``,
  ``robust_step_infeasible``, ``robust_step_unavailable``, ``violation``, ``outside_belief``;
* ``clean``: runs with no infeasible Problem 1 and no lost event — the premise of Theorem 1
  read strictly; ``clean satisfied`` counts those that satisfy the task.

Claims checked (exit code 1 when one fails): with the robust first step every run satisfies
the task and none has a lost event; in both modes every clean run satisfies the task.
Writes the results databases ``<out>-<scenario>[-adversarial].sqlite`` (resumable; ``stmpc
export`` turns them into CSV) and ``<out>.md``.

Example::

    python scripts/check_theorem1.py                      # 100 runs a cell
    python scripts/check_theorem1.py --runs 20 --out /tmp/theorem1
    python scripts/check_theorem1.py --scenario scenarios/drone.toml --K 0.05 --T-max 5
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


#: Grid of each shipped scenario when --K / --T-max are not given.
DEFAULT_GRIDS = {"drone": ([0.001, 0.05, 0.3], [5, 10]), "planar": ([0.05, 0.15], [5])}
LOST = ("unsafe_first_step", "robust_step_infeasible", "robust_step_unavailable", "violation",
        "outside_belief")


def main(argv: list[str] | None = None) -> int:
    """Run the sweeps, print and write the table, check the claims."""
    from stmpc.io.scenario_file import load_scenario

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", type=Path, nargs="+",
                        default=[ROOT / "scenarios" / "drone.toml",
                                 ROOT / "scenarios" / "planar.toml"])
    parser.add_argument("--runs", type=int, default=100,
                        help="seeds per uniform/vertex cell (default 100)")
    parser.add_argument("--K", type=float, nargs="+", default=None)
    parser.add_argument("--T-max", type=int, nargs="+", default=None, dest="T_max")
    parser.add_argument("--workers", type=int, default=None, help="default: all cores")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "theorem1",
                        help="prefix of the results files (default results/theorem1)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    header = ("| scenario | controller | disturbance | T_max | K | runs | satisfied | min ρ | "
              "infeasible | unsafe step | lost | clean | clean satisfied |")
    lines = [header, "|" + "---|" * 13]
    ok, computed, resumed = True, 0, 0
    for path in args.scenario:
        scenario = load_scenario(path)
        K_grid, T_grid = DEFAULT_GRIDS.get(scenario.name, ([scenario.controller.K],
                                                           [scenario.controller.T_max]))
        K_grid, T_grid = args.K or K_grid, args.T_max or T_grid
        records = []
        for disturbances, seeds, suffix in ((("uniform", "vertex"), range(args.runs), ""),
                                            (("adversarial",), range(1), "-adversarial")):
            outcome = _sweep(scenario, K_grid, T_grid, disturbances, seeds,
                             Path(f"{args.out}-{scenario.name}{suffix}"), args.workers)
            if outcome is None:
                return 1
            records += outcome.records
            computed, resumed = computed + outcome.computed, resumed + outcome.resumed
        rows, cell_ok = _table(scenario.name, records)
        lines += rows
        ok = ok and cell_ok
    table = "\n".join(lines)
    print(table)
    wall = time.perf_counter() - start
    verdict = "all claims hold" if ok else "A CLAIM FAILS"
    print(f"\n{computed} runs simulated, {resumed} resumed; {verdict}; wall time {wall:.1f} s")
    names = " ".join(str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)
                     for p in args.scenario)
    args.out.with_suffix(".md").write_text(
        f"Theorem 1 check: `python scripts/check_theorem1.py --runs {args.runs} --scenario "
        f"{names}`\n\n{table}\n\n{verdict}\n")
    return 0 if ok else 1


def _sweep(scenario, K_grid, T_grid, disturbances, seeds, out: Path, workers):
    """One sweep over both controller modes; ``None`` (after printing why) when a run failed."""
    from stmpc.experiments.grid import Sweep
    from stmpc.experiments.sweep import run_sweep

    sweep = Sweep.grid(K_grid, T_grid, seeds, robust_first_step=(True, False),
                       disturbances=disturbances)
    outcome = run_sweep(scenario, sweep, results=out, workers=workers)
    if outcome.failures:
        for failure in outcome.failures:
            print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
        return None
    return outcome


def _table(name: str, records) -> tuple[list[str], bool]:
    """Rows of the table for one scenario and whether its claims hold."""
    groups: dict[tuple, list] = {}
    for r in records:
        groups.setdefault((not r.robust_first_step, r.disturbance, r.T_max, r.K), []).append(r)
    rows, ok = [], True
    for (paper, disturbance, T_max, K), runs in sorted(groups.items()):
        infeasible = [r for r in runs if "infeasible" in r.event_counts]
        unsafe = [r for r in runs if "unsafe_first_step" in r.event_counts]
        lost = [r for r in runs if any(kind in r.event_counts for kind in LOST)]
        clean = [r for r in runs if r not in infeasible and r not in lost]
        satisfied = sum(r.satisfied for r in runs)
        clean_ok = sum(r.satisfied for r in clean)
        if clean_ok != len(clean) or (not paper and (satisfied != len(runs) or lost)):
            ok = False
        low = min(r.robustness for r in runs)
        rows.append(f"| {name} | {'paper' if paper else 'robust first step'} | {disturbance} | "
                    f"{T_max} | {K:g} | {len(runs)} | {satisfied} | {low:.3g} | "
                    f"{len(infeasible)} | {len(unsafe)} | {len(lost)} | {len(clean)} | "
                    f"{clean_ok} |")
    return rows, ok


if __name__ == "__main__":
    sys.exit(main())
