"""The drone case study driven step by step, as a controller on a real plant would be.

The controller never simulates: ``start(x0)`` and ``measure(t, x)`` return a Decision (the
inputs to apply, and when to measure next); the plant here is the linear model with a
disturbance drawn from ``W`` at every step, standing in for hardware.

    python3 examples/stepwise_drone.py [--K 0.05] [--T-max 5] [--seed 0]
"""

from __future__ import annotations

import argparse

import numpy as np

import stmpc
from stmpc.semantics import task_robustness


def main(argv: list[str] | None = None) -> int:
    """Run one task of the drone with the step-wise controller; print every decision."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--K", type=float, default=0.05)
    parser.add_argument("--T-max", type=int, default=5, dest="T_max")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    problem = stmpc.load_problem("drone")
    ctl = stmpc.SelfTriggeredController(problem, K=args.K, T_max=args.T_max)
    rng = np.random.default_rng(args.seed)
    lower, upper = -0.05 * np.ones(2), 0.05 * np.ones(2)  # W of the drone, a box
    A, B = problem.system.A, problem.system.B

    x = np.asarray(problem.x0, dtype=float)
    states = [x]
    d = ctl.start(x)
    while True:
        print(f"t = {d.t:2d}  measure x = [{x[0]:7.3f}, {x[1]:6.3f}]  apply {d.tau} input(s) "
              f"{np.round(d.inputs.ravel(), 3).tolist()}  next at {d.next_t}  ({d.reason})")
        for u in d.inputs:  # the plant: hardware or a simulator, here the model plus w in W
            x = A @ x + B @ u + rng.uniform(lower, upper)
            states.append(x)
        if d.next_t >= problem.horizon:
            break
        d = ctl.measure(d.next_t, x)
    rho = task_robustness(problem.task, np.array(states))
    samples = len(ctl.history().triggers)
    print(f"measurements {samples} of {problem.horizon}; robustness {rho:.4f} "
          f"({'satisfied' if rho >= 0 else 'violated'})")
    return 0 if rho >= 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
