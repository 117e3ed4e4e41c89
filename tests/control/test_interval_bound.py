"""Lower bounds on the cost of an interval and of a trigger schedule (DESIGN.md §3.10) on
1-D integrators whose answers are known in closed form."""

from __future__ import annotations

import numpy as np
import pytest

import stmpc
from stmpc.control.interval_bound import (
    interval_cost_bound,
    schedule_cost_bound,
    sequence_targets,
)


def _integrator(task: str, horizon: int, u_max: float = 5.0):
    return stmpc.Problem(
        name="integrator",
        system=stmpc.LinearSystem([[1.0]], [[1.0]], ("x",), ("u",)),
        X=stmpc.Box([-10.0], [10.0]), U=stmpc.Box([-u_max], [u_max]),
        W=stmpc.Box([-0.1], [0.1]), x0=[0.0], horizon=horizon, task=task,
        cost=stmpc.Quadratic(),
    )


def test_interval_bound_of_a_reach_task():
    # x_{t+1} = x + u + w, |w| <= 0.1, F[0,3] x in [1,2], tau >= 4: the sequence w = -0.1 needs
    # u_0 + u_1 + u_2 >= 1.3 (its cheapest witness is t = 3), which then also serves w = +0.1
    # (1.6) and the nominal (1.3): the least cost is 3 (1.3/3)^2 = 1.69/3.
    scenario = _integrator("F[0,3] (x in [1,2])", 4)
    bound = interval_cost_bound(scenario, 0, np.zeros(1), scenario.normal_form.all_indices, 4)
    assert bound.cost == pytest.approx(1.69 / 3, rel=1e-7)
    assert np.allclose(bound.inputs.ravel(), [1.3 / 3] * 3 + [0.0], atol=1e-6)
    assert {at for _, _, at in bound.witness} == {3}
    # an interval that ends before the deadline imposes nothing
    assert interval_cost_bound(scenario, 0, np.zeros(1), scenario.normal_form.all_indices,
                               2).cost == pytest.approx(0.0, abs=1e-12)


def test_interval_bound_proves_an_interval_impossible():
    # |u| <= 0.5 cannot take x from 0 into [1,2] by t = 1, under any disturbance sequence
    scenario = _integrator("F[0,1] (x in [1,2])", 2, u_max=0.5)
    bound = interval_cost_bound(scenario, 0, np.zeros(1), scenario.normal_form.all_indices, 2)
    assert bound.cost == np.inf and bound.inputs is None


def test_sequence_targets_rows_match_the_trajectories():
    scenario = _integrator("F[0,3] (x in [1,2])", 4)
    targets = sequence_targets(scenario, 0, np.zeros(1), scenario.normal_form.all_indices, 4,
                               nominal=False)
    assert len(targets.decisions) == 2  # one per vertex of W, one U'
    u = np.array([1.3 / 3] * 3 + [0.0])
    G, g = targets.always
    assert np.all(G @ u <= g + 1e-12)
    for _, _, options in targets.decisions:
        met = [at for at, G, g in options if np.all(G @ u <= g + 1e-9)]
        assert 3 in met


def test_schedule_bound_of_one_segment_is_the_interval_bound():
    scenario = _integrator("F[0,3] (x in [1,2])", 4)
    bound = schedule_cost_bound(scenario, np.zeros(1), scenario.normal_form.all_indices, (0,),
                                problem1=False)
    assert bound.cost == pytest.approx(1.69 / 3, rel=1e-6)


def test_schedule_bound_with_realised_and_favourable_disturbances():
    # F[3,3] x in [1,2], triggers at 0 and 2: from the state measured at 2, the second
    # segment's sequences w = -0.1, +0.1 need x_2 + u_2 in [1.1, 1.9], with x_2 = u_0 + u_1 +
    # w_0 + w_1. Realised w = (0.05, 0.05): u_0 + u_1 + u_2 >= 1.0, least cost 3 (1/3)^2;
    # the most favourable w = (0.1, 0.1): >= 0.9, least cost 3 (0.3)^2.
    scenario = _integrator("F[3,3] (x in [1,2])", 4)
    indices = scenario.normal_form.all_indices
    fixed = schedule_cost_bound(scenario, np.zeros(1), indices, (0, 2), problem1=False,
                                realised=np.array([[0.05], [0.05]]))
    assert fixed.cost == pytest.approx(1.0 / 3, rel=1e-6)
    free = schedule_cost_bound(scenario, np.zeros(1), indices, (0, 2), problem1=False)
    assert free.cost == pytest.approx(0.27, rel=1e-6)


@pytest.mark.slow
def test_interval_bound_script_and_a_real_two_sample_run():
    """scripts/interval_bound.py's cell on one seed is consistent (LB_0 ≤ floor ≤ LB_r), and
    the schedule bound of a run's own disturbances is below what the interval-aware controller's
    two-sample run with those disturbances actually costs."""
    import importlib.util
    from dataclasses import replace
    from pathlib import Path

    from stmpc import load_problem
    from stmpc.control.closed_loop import RunOptions, SelfTriggeredController

    path = Path(__file__).resolve().parents[2] / "scripts" / "interval_bound.py"
    spec = importlib.util.spec_from_file_location("interval_bound_script", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    drone = load_problem("drone")
    row = script.cell_bounds(drone, 0.05, "uniform", 1, 0.05, {})
    assert row["lb0"] <= row["floor"] <= row["lb_mean"] + 1e-12
    on = SelfTriggeredController(drone, replace(drone.controller, K=0.05, T_max=10,
                                                interval_aware=True, interval_budget=1.2,
                                                interval_budget_basis="plan"))
    run = on.run(RunOptions("uniform", 1))
    assert run.trigger_times == (0, 10)
    bound = schedule_cost_bound(drone, drone.x0, drone.normal_form.all_indices, (0, 10), 0.05,
                                realised=np.asarray(run.disturbances))
    assert 1.0 < bound.cost <= run.cost + 1e-9
