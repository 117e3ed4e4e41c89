"""Closed-loop runs with a state cost: the drone still meets its task, the run's cost is ``J``
on the realised states, the step-wise interface and the interval-aware planner work with it,
and the reference-tracking example pulls the altitude towards its reference."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import stmpc
from stmpc.problem.cost import QuadraticInputCost

ROOT = Path(__file__).resolve().parents[2]
TRACK = QuadraticInputCost(Q=np.diag([0.05, 0.0]), terminal=np.diag([0.5, 0.5]),
                           reference=np.array([13.0, 0.0]))


@pytest.fixture(scope="module")
def drone_tracking():
    drone = stmpc.load_problem("drone")
    return replace(drone, cost=TRACK)


def realised_J(run) -> float:
    e = run.states - np.array([13.0, 0.0])
    return float(np.sum(run.inputs ** 2) + 0.05 * np.sum(e[1:, 0] ** 2)
                 + 0.5 * np.sum(e[-1] ** 2))


@pytest.mark.parametrize("seed", [0, 1])
def test_drone_with_a_state_cost_meets_the_task(drone_tracking, seed):
    ctl = stmpc.SelfTriggeredController(drone_tracking, K=0.05, T_max=5)
    run = ctl.run(stmpc.RunOptions(disturbance="vertex" if seed else "uniform", seed=seed))
    assert run.satisfied
    assert run.cost == pytest.approx(realised_J(run), rel=1e-12)
    assert run.cost > float(np.sum(run.inputs ** 2))  # the state part is counted


def test_tracking_pulls_the_final_altitude_to_the_reference(drone_tracking):
    plain = stmpc.load_problem("drone")
    options = stmpc.RunOptions(seed=2)
    a = stmpc.SelfTriggeredController(plain, K=0.05, T_max=5).run(options)
    b = stmpc.SelfTriggeredController(drone_tracking, K=0.05, T_max=5).run(options)
    assert b.satisfied
    assert abs(b.states[-1, 0] - 13.0) < abs(a.states[-1, 0] - 13.0)


def test_stepwise_and_periodic_controllers_with_a_state_cost(drone_tracking):
    ctl = stmpc.SelfTriggeredController(drone_tracking, K=0.05, T_max=5)
    A, B = drone_tracking.system.A, drone_tracking.system.B
    x = np.asarray(drone_tracking.x0, dtype=float)
    d = ctl.start(x)
    states, inputs = [x], []
    while True:
        for u in d.inputs:
            inputs.append(u)
            x = A @ x + B @ u
            states.append(x)
        if d.next_t >= drone_tracking.horizon:
            break
        d = ctl.measure(d.next_t, x)
    states = np.array(states)
    assert stmpc.plan(drone_tracking, 0, drone_tracking.x0,
                      drone_tracking.normal_form.all_indices, 0.05).feasible
    from stmpc.semantics.robustness import task_robustness

    assert task_robustness(drone_tracking.task, states) >= 0
    periodic = stmpc.PeriodicController(drone_tracking, K=0.05).run(stmpc.RunOptions(seed=0))
    assert periodic.satisfied and periodic.cost == pytest.approx(realised_J(periodic))


def test_interval_aware_planning_with_a_state_cost(drone_tracking):
    sc = drone_tracking.with_settings(interval_aware=True, interval_budget=0.1,
                                      interval_budget_basis="run")
    run = stmpc.SelfTriggeredController(sc, K=0.05, T_max=10).run(stmpc.RunOptions(seed=0))
    assert run.satisfied
    assert any(e.kind == "interval_plan" for e in run.events)
    assert run.cost == pytest.approx(realised_J(run), rel=1e-12)


def test_a_lost_measurement_with_a_state_cost(drone_tracking):
    ctl = stmpc.SelfTriggeredController(drone_tracking, K=0.05, T_max=5)
    run = ctl.run(stmpc.RunOptions(seed=0, drop_measurements=(5,)))
    assert [e.kind for e in run.events] == ["measurement_dropped"]
    assert run.satisfied and run.cost == pytest.approx(realised_J(run), rel=1e-12)
