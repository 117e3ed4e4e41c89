"""A plant the controller does not model: the drone with quadratic air drag.

The controller plans with the linear model ``x+ = A x + B u + w``; the plant adds a drag force
``−c · v · |v|`` on the velocity. As long as the drag's effect on one step stays inside ``W``
the guarantee still holds; with a large drag coefficient it does not, and the controller reports
measurements outside its predicted beliefs (event ``outside_belief``) and recovers from them.

    python3 examples/drone_with_drag.py [--drag 0.002] [--runs 10]
"""

from __future__ import annotations

import argparse

import numpy as np

import stmpc


def main(argv: list[str] | None = None) -> int:
    """Simulate runs of the drone with drag through :func:`stmpc.simulate`; print a summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drag", type=float, default=0.002, help="drag coefficient c")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--K", type=float, default=0.05)
    args = parser.parse_args(argv)

    problem = stmpc.load_problem("drone")
    A, B = problem.system.A, problem.system.B
    dt = 0.5  # the drone's sampling period (A = [[1, dt], [0, 1]])

    def drone_with_drag(t, x, u, rng):
        w = rng.uniform(-0.05, 0.05, size=2)
        drag = np.array([0.0, -args.drag * dt * x[1] * abs(x[1])])
        return A @ x + B @ u + w + drag

    ctl = stmpc.SelfTriggeredController(problem, K=args.K, T_max=5)
    plant = stmpc.CallablePlant(drone_with_drag, problem.system)
    runs = [stmpc.simulate(ctl, plant, seed=s) for s in range(args.runs)]
    satisfied = sum(r.satisfied for r in runs)
    outside = sum(any(e.kind == "outside_belief" for e in r.events) for r in runs)
    largest = max(float(np.abs(r.disturbances).max()) for r in runs)
    print(f"drag c = {args.drag}: {satisfied}/{len(runs)} runs satisfied, "
          f"{np.mean([r.samples for r in runs]):.2f} measurements per run, "
          f"{outside} runs saw a measurement outside the beliefs; "
          f"largest effective disturbance {largest:.4f} (W: 0.05)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
