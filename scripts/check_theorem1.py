"""Theorem 1 in practice: closed-loop runs of the drone in both controller modes.

For every cell of K × T_max × disturbance model (uniform and vertex, DESIGN.md §4) and both
controller modes — the default with the robust first step (DESIGN.md §3.7) and the paper's
controller (``--paper``) — ``--runs`` seeded runs are simulated and counted:

* ``satisfied``: robustness of the whole task on the realised trajectory ≥ 0 (recomputed from
  the states by :func:`stmpc.semantics.robustness.task_robustness`);
* ``infeasible``: runs in which Problem 1 was infeasible at some trigger (DESIGN.md §3.3);
* ``unsafe step``: runs in which the trigger-time procedure found the belief one step ahead
  outside the feasible sets and the planned input was applied anyway (τ = 1 is the floor);
* ``clean``: runs with neither — the premise of Theorem 1 read strictly (Problem 1 feasible
  *and* every applied step inside the feasible sets); ``clean satisfied`` counts those that
  satisfy the task.

Claims checked (exit code 1 when one fails): with the robust first step every run satisfies
the task and no Problem 1 is infeasible; in both modes every clean run satisfies the task.
Writes the results database ``<out>.sqlite`` (resumable; ``stmpc export`` turns it into CSV)
and ``<out>.md``.

Example::

    python scripts/check_theorem1.py                      # 200 runs a cell, ~2-4 min on 2 cores
    python scripts/check_theorem1.py --runs 20 --out /tmp/theorem1
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    """Run the sweep, print and write the table, check the claims."""
    from stmpc.experiments.grid import Sweep
    from stmpc.experiments.sweep import run_sweep
    from stmpc.io.scenario_file import load_scenario

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "drone.toml")
    parser.add_argument("--runs", type=int, default=200, help="seeds per cell (default 200)")
    parser.add_argument("--K", type=float, nargs="+", default=[0.001, 0.05, 0.3])
    parser.add_argument("--T-max", type=int, nargs="+", default=[5, 10], dest="T_max")
    parser.add_argument("--workers", type=int, default=None, help="default: all cores")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "theorem1",
                        help="prefix of the results database <out>.sqlite and the table "
                             "<out>.md (default results/theorem1)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    scenario = load_scenario(args.scenario)
    sweep = Sweep.grid(args.K, args.T_max, range(args.runs), robust_first_step=(True, False),
                       disturbances=("uniform", "vertex"))
    outcome = run_sweep(scenario, sweep, results=args.out, workers=args.workers)
    if outcome.failures:
        for failure in outcome.failures:
            print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
        return 1
    groups: dict[tuple, list] = {}
    for r in outcome.records:
        groups.setdefault((not r.robust_first_step, r.disturbance, r.T_max, r.K), []).append(r)
    header = ("| controller | disturbance | T_max | K | runs | satisfied | infeasible | "
              "unsafe step | clean | clean satisfied |")
    lines = [header, "|" + "---|" * 10]
    ok = True
    for (paper, disturbance, T_max, K), runs in sorted(groups.items()):
        infeasible = [r for r in runs if "infeasible" in r.event_counts]
        unsafe = [r for r in runs if "unsafe_first_step" in r.event_counts]
        clean = [r for r in runs if r not in infeasible and r not in unsafe]
        satisfied = sum(r.satisfied for r in runs)
        clean_ok = sum(r.satisfied for r in clean)
        if clean_ok != len(clean) or (not paper and (satisfied != len(runs) or infeasible)):
            ok = False
        lines.append(f"| {'paper' if paper else 'robust first step'} | {disturbance} | "
                     f"{T_max} | {K:g} | {len(runs)} | {satisfied} | {len(infeasible)} | "
                     f"{len(unsafe)} | {len(clean)} | {clean_ok} |")
    table = "\n".join(lines)
    print(table)
    wall = time.perf_counter() - start
    verdict = "all claims hold" if ok else "A CLAIM FAILS"
    print(f"\n{outcome.computed} runs simulated, {outcome.resumed} resumed; {verdict}; "
          f"wall time {wall:.1f} s")
    args.out.with_suffix(".md").write_text(
        f"Theorem 1 check: `python scripts/check_theorem1.py --runs {args.runs}` on "
        f"{scenario.name}\n\n{table}\n\n{verdict}\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
