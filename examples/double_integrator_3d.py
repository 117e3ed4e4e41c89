"""A 3-D double integrator (6 states, 3 inputs) with two targets in windows and an obstacle.

The packaged scenario ``double_integrator_3d``: visit a first box in ``[3, 8]``, a second in
``[12, 16]``, never enter the obstacle, stay in the arena. Runs the self-triggered controller
and the periodic baseline on the same seeds and prints the Table-I-style figures (mean
trigger interval, measurements per run, cost, satisfaction), then draws the runs' positions.

    python3 examples/double_integrator_3d.py [--runs 10] [--K 0.15] [--T-max 5] [--out FIG.png]
"""

from __future__ import annotations

import argparse

import numpy as np

import stmpc


def main(argv: list[str] | None = None) -> int:
    """Simulate both controllers on the 6-state scenario and print their figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--K", type=float, default=0.15)
    parser.add_argument("--T-max", type=int, default=5, dest="T_max")
    parser.add_argument("--out", default=None, help="also draw px, py, pz of the runs here")
    args = parser.parse_args(argv)

    problem = stmpc.load_problem("double_integrator_3d")
    triggered = stmpc.SelfTriggeredController(problem, K=args.K, T_max=args.T_max)
    periodic = stmpc.PeriodicController(problem, triggered.settings,
                                        feasible_sets=triggered.feasible_sets)
    print(f"{problem.name}: {problem.system.n} states, {problem.system.m} inputs, "
          f"T = {problem.horizon}, {triggered.feasible_sets.n_polytopes} feasible-set members")
    results = {}
    for name, ctl in (("self-triggered", triggered), ("periodic", periodic)):
        runs = [ctl.run(stmpc.RunOptions("uniform", seed)) for seed in range(args.runs)]
        results[name] = runs
        print(f"{name:>15}: mean interval {np.mean([r.mean_interval for r in runs]):.2f}, "
              f"{np.mean([r.samples for r in runs]):.2f} measurements per run, "
              f"mean cost {np.mean([r.cost for r in runs]):.4f}, "
              f"satisfied {100 * np.mean([r.satisfied for r in runs]):.0f}%, "
              f"min robustness {min(r.robustness for r in runs):.4f}")
    if args.out:
        from stmpc.plotting import plot_trajectories

        fig = plot_trajectories(problem, [r.to_dict() for r in results["self-triggered"]],
                                title=f"{problem.name}, K = {args.K}", states=["px", "py", "pz"])
        fig.savefig(args.out)
        print(f"wrote {args.out}")
    return 0 if all(r.satisfied for r in results["self-triggered"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
