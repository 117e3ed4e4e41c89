"""The drone with a state cost: track a hover altitude while meeting the task.

The packaged drone's cost is the input energy ``Σ u_t²``. Here the same problem is built in
Python with a quadratic cost that also weighs the distance to a reference altitude ``r`` and,
at the horizon, the distance to hovering there::

    J = Σ_t u_t² + Σ_{t≥1} q·(z_t − r)² + p·((z_T − r)² + v_T²)

The task's constraints are unchanged, so every run still meets them; the state term pulls the
altitude towards ``r`` inside what the task allows.

    python3 examples/reference_tracking.py [--r 13] [--q 0.05] [--p 1] [--runs 5]
"""

from __future__ import annotations

import argparse

import numpy as np

import stmpc


def drone_problem(cost: stmpc.Quadratic):
    """The packaged drone (scenarios/drone.toml) written in Python, with ``cost``."""
    drone = stmpc.load_problem("drone")
    return stmpc.Problem(system=drone.system, X=drone.X, U=drone.U, W=drone.W, x0=drone.x0,
                         task=drone.source["task"]["spec"], horizon=drone.horizon, cost=cost,
                         name="drone_tracking")


def main(argv: list[str] | None = None) -> int:
    """Run the controller with and without the tracking term on the same seeds; print both."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--r", type=float, default=13.0, help="reference altitude")
    parser.add_argument("--q", type=float, default=0.05, help="weight on (z - r)^2")
    parser.add_argument("--p", type=float, default=1.0, help="terminal weight")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--K", type=float, default=0.05)
    args = parser.parse_args(argv)

    tracking = stmpc.Quadratic(Q=[args.q, 0.0], terminal=args.p, reference=[args.r, 0.0])
    for label, cost in (("input energy", stmpc.Quadratic()), ("tracking", tracking)):
        problem = drone_problem(cost)
        ctl = stmpc.SelfTriggeredController(problem, K=args.K, T_max=5)
        runs = [ctl.run(stmpc.RunOptions(seed=s)) for s in range(args.runs)]
        satisfied = sum(r.satisfied for r in runs)
        error = np.mean([np.sqrt(np.mean((r.states[1:, 0] - args.r) ** 2)) for r in runs])
        final = np.mean([abs(r.states[-1, 0] - args.r) for r in runs])
        energy = np.mean([float(np.sum(r.inputs ** 2)) for r in runs])
        cost_mean = np.mean([r.cost for r in runs])
        print(f"{label:12s}: {satisfied}/{len(runs)} satisfied, mean J {cost_mean:.4f}, "
              f"input energy {energy:.4f}, rms |z - r| {error:.3f}, "
              f"final |z_T - r| {final:.3f}, "
              f"{np.mean([r.samples for r in runs]):.2f} measurements per run")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
