"""How few samples can a run take at a bounded cost? Lower bounds for Table I's T_max = 10
cells of the drone (DESIGN.md §3.10, :mod:`stmpc.control.interval_bound`).

With ``T = 20`` and ``T_max = 10`` a run takes 2 samples only with the trigger instants
``(0, 10)``, and the issue's target (samples per run within 10% of ⌈T/T_max⌉ = 2) needs a mean
of at most 2.2 samples, so the first interval must be 10 (the plan at ``t = 0`` is the same in
every run: the same ``x0``). For each cell, disturbance model and seed this script computes

* the default controller's run and its cost (the reference of the target's cost bound);
* ``LB_r``: a lower bound on the cost of run ``r`` if it took the instants ``(0, 10)``, every
  trigger's plan a solution of Problem 1 at ``K`` (the issue's controller class), with the
  run's own disturbances (:func:`~stmpc.control.interval_bound.schedule_cost_bound`);
* ``LB_0``: a lower bound on the cost of the first 10 inputs of any plan earning ``τ = 10`` at
  ``t = 0`` (:func:`~stmpc.control.interval_bound.interval_cost_bound`), which every run pays.

A mean of at most 2.2 samples over 20 runs leaves at most 4 runs with more than 2, so the mean
cost is at least ``(Σ of the 16 smallest LB_r + 4·LB_0) / 20``; when that exceeds 1.15 times
the default controller's mean cost, the target is unattainable in that cell. ``LB_r`` is
nondecreasing in ``K`` (a larger margin only adds rows), so the cells with ``K ≤ 0.05`` share
the bound computed at ``K = 0.001``. Example (about 11 min on a shared 2-core machine)::

    python scripts/interval_bound.py --runs 20
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

CELLS = (0.3, 0.05, 0.03, 0.001)  #: Table I's K at T_max = 10
COST_BOUND = 1.15
SAMPLES = 2.2


def cell_bounds(scenario, K: float, disturbance: str, runs: int, K_bound: float,
                cache: dict) -> dict:
    """The default controller's runs and the bounds of the module docstring for one cell."""
    from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
    from stmpc.control.interval_bound import interval_cost_bound, schedule_cost_bound

    indices = scenario.normal_form.all_indices
    controller = SelfTriggeredController(scenario, replace(scenario.controller, K=K, T_max=10))
    results = [controller.run(RunOptions(disturbance, seed)) for seed in range(runs)]
    default = float(np.mean([r.cost for r in results]))
    lbs, hint = [], ()
    for seed, run in enumerate(results):
        key = (disturbance, seed, K_bound)
        if key not in cache:
            bound = schedule_cost_bound(scenario, scenario.x0, indices, (0, 10), K_bound,
                                        realised=np.asarray(run.disturbances), hint=hint)
            cache[key] = bound
        hint = cache[key].witness
        lbs.append(cache[key].cost)
    lb0 = interval_cost_bound(scenario, 0, scenario.x0, indices, 10, K_bound).cost
    lbs_sorted = sorted(lbs)
    spare = int(np.floor(runs * (SAMPLES - 2.0) + 1e-9))  # runs allowed more than 2 samples
    floor = (sum(lbs_sorted[:runs - spare]) + spare * lb0) / runs
    return {"K": K, "disturbance": disturbance, "default_cost": default,
            "default_samples": float(np.mean([r.samples for r in results])),
            "lb_mean": float(np.mean(lbs)), "lb_min": min(lbs), "lb0": lb0, "floor": floor,
            "ratio": floor / default, "unattainable": floor > COST_BOUND * default}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--disturbances", default="uniform",
                        help="comma separated (vertex: its branch and bound takes over 20 min "
                             "a cell on a shared 2-core machine)")
    args = parser.parse_args(argv)
    from stmpc import load_problem

    start = time.perf_counter()
    scenario = load_problem("drone")
    cache: dict = {}
    print("| disturbance | K | default: samples / mean cost | mean LB_r (min) | LB_0 | "
          "floor on the mean cost at ≤ 2.2 samples | floor / default | target |")
    print("|---|---|---|---|---|---|---|---|")
    for disturbance in filter(None, args.disturbances.split(",")):
        for K in CELLS:
            row = cell_bounds(scenario, K, disturbance, args.runs, K if K > 0.05 else 0.001,
                              cache)
            verdict = ("unattainable" if row["unattainable"]
                       else f"not excluded (≤ {COST_BOUND}×)")
            print(f"| {disturbance} | {K:g} | {row['default_samples']:.2f} / "
                  f"{row['default_cost']:.4f} | {row['lb_mean']:.4f} ({row['lb_min']:.4f}) | "
                  f"{row['lb0']:.4f} | {row['floor']:.4f} | {row['ratio']:.3f} | {verdict} |",
                  flush=True)
    print(f"\nWall time {time.perf_counter() - start:.0f} s "
          f"(python scripts/interval_bound.py --runs {args.runs})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
