"""Benchmarks of stmpc, one function per section (speed is measured here, never in tests).

Sections (``--section``):

* ``planner`` — Problem 1 on the drone (DESIGN.md §4) at ``t = 0`` for each K in ``--K``:
  ``--repeats`` solves with the branch and bound (``bnb``) and ``--scip-repeats`` with SCIP,
  each timed as the planner reports it (``PlanResult.solve_time``: build + solve). Prints the
  median, the interquartile range and min/max per solver and K, the ratio of the medians, the
  optimal costs, and the machine's core count. The first ``bnb`` call of a fresh planner (which
  also builds the cached rows of ``(t, I)``) is reported on its own as ``cold``.

Example::

    python scripts/bench.py --section planner
    python scripts/bench.py --section planner --repeats 200 --scip-repeats 3 --K 0.05 0.3
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DRONE = ROOT / "scenarios" / "drone.toml"


def _stats(times_s: list[float]) -> dict[str, float]:
    """Median, IQR, min and max of a list of seconds, in milliseconds."""
    ms = np.asarray(times_s) * 1e3
    q1, med, q3 = np.percentile(ms, [25, 50, 75])
    return {"median": med, "iqr": q3 - q1, "min": ms.min(), "max": ms.max()}


def bench_planner(args: argparse.Namespace) -> int:
    """Problem 1 at t = 0 on the drone: bnb vs SCIP (see the module docstring)."""
    from stmpc.experiments.scenario_file import load_scenario
    from stmpc.planning import Planner, PlannerSettings

    scenario = load_scenario(args.scenario)
    indices = scenario.normal_form.all_indices
    x0 = scenario.x0
    rows = []
    for K in args.K:
        cold = Planner(scenario).plan(0, x0, indices, K, settings=PlannerSettings(solver="bnb"))
        planner = Planner(scenario)
        results = {}
        for solver, repeats in (("bnb", args.repeats), ("scip", args.scip_repeats)):
            if repeats <= 0:
                continue
            settings = PlannerSettings(solver=solver)
            runs = [planner.plan(0, x0, indices, K, settings=settings) for _ in range(repeats)]
            bad = [r.status for r in runs if r.status != "optimal"]
            if bad:
                print(f"K = {K}: {solver} returned {sorted(set(bad))}", file=sys.stderr)
                return 1
            results[solver] = (runs[-1], _stats([r.solve_time for r in runs]), repeats)
        rows.append((K, cold, results))
    print(f"Problem 1, drone at t = 0 ({args.scenario.name}); machine: {os.cpu_count()} cores")
    print("times in ms (PlanResult.solve_time: build + solve)\n")
    header = (f"{'K':>6} {'solver':>6} {'n':>4} {'median':>9} {'IQR':>8} {'min':>8} {'max':>8} "
              f"{'nodes':>6} {'cost':>10}")
    print(header)
    print("-" * len(header))
    for K, cold, results in rows:
        for solver, (last, st, n) in results.items():
            print(f"{K:>6g} {solver:>6} {n:>4d} {st['median']:>9.3f} {st['iqr']:>8.3f} "
                  f"{st['min']:>8.3f} {st['max']:>8.3f} {last.nodes:>6d} {last.cost:>10.6f}")
        print(f"{K:>6g} {'cold':>6} {1:>4d} {cold.solve_time * 1e3:>9.3f} {'':>8} {'':>8} "
              f"{'':>8} {cold.nodes:>6d} {cold.cost:>10.6f}")
        if "bnb" in results and "scip" in results:
            ratio = results["scip"][1]["median"] / results["bnb"][1]["median"]
            print(f"{K:>6g} {'ratio':>6}      scip/bnb median = {ratio:.0f}x")
    return 0


#: Section name -> (function, one-line description).
SECTIONS: dict[str, tuple[Callable[[argparse.Namespace], int], str]] = {
    "planner": (bench_planner, "Problem 1 on the drone at t = 0, bnb vs SCIP"),
}


def build_parser() -> argparse.ArgumentParser:
    """The command line of the benchmarks."""
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="\n".join(f"  {name}: {desc}" for name, (_, desc) in SECTIONS.items()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--section", choices=sorted(SECTIONS), action="append",
                        help="section to run (repeatable; default: all)")
    parser.add_argument("--scenario", type=Path, default=DRONE,
                        help="scenario file (default: scenarios/drone.toml)")
    parser.add_argument("--K", type=float, nargs="+", default=[0.001, 0.05, 0.15, 0.3],
                        help="robustness thresholds (planner section)")
    parser.add_argument("--repeats", type=int, default=50, help="bnb solves per K")
    parser.add_argument("--scip-repeats", type=int, default=5, help="SCIP solves per K")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the chosen sections in order; the exit code is the first non-zero one."""
    args = build_parser().parse_args(argv)
    code = 0
    for name in args.section or list(SECTIONS):
        func, _ = SECTIONS[name]
        code = code or func(args)
    return code


if __name__ == "__main__":
    sys.exit(main())
