"""The step-wise controller (start / measure), plants as plug-ins, and the simulate loop."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from stmpc.control.closed_loop import (
    OpenLoopController,
    PeriodicController,
    RunOptions,
    SelfTriggeredController,
)
from stmpc.control.plant import CallablePlant, LinearPlant, ReplayPlant
from stmpc.control.simulate import simulate
from stmpc.errors import StmpcError


@pytest.fixture(scope="module")
def controller(drone, tmp_path_factory):
    return SelfTriggeredController(drone, K=0.05, T_max=5,
                                   cache_dir=tmp_path_factory.mktemp("c"))


def _same(a, b):
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.inputs, b.inputs)
    assert a.trigger_times == b.trigger_times
    assert [(e.t, e.kind) for e in a.events] == [(e.t, e.kind) for e in b.events]


def test_a_hand_written_loop_over_start_and_measure_equals_run(controller, drone):
    reference = controller.run(RunOptions("vertex", 4))
    ctl = controller.fork()
    x, t = np.array(drone.x0, dtype=float), 0
    d = ctl.start(x)
    triggers = [d.t]
    while True:
        assert d.inputs.shape == (d.tau, 1) and d.next_t == d.t + d.tau
        for u in d.inputs:
            x = drone.system.step(x, u, reference.disturbances[t])
            t += 1
        if d.next_t >= drone.horizon:
            break
        d = ctl.measure(d.next_t, x)
        triggers.append(d.t)
    assert tuple(triggers) == reference.trigger_times
    np.testing.assert_array_equal(x, reference.states[-1])


def test_replaying_a_runs_disturbances_reproduces_it(controller, drone):
    reference = controller.run(RunOptions("uniform", 11))
    again = simulate(controller, ReplayPlant(drone.system, reference.disturbances), seed=99)
    _same(reference, again)


def test_interleaved_simulations_equal_sequential_ones(controller, drone):
    seeds = [1, 2, 3, 5]
    sequential = [controller.run(RunOptions("vertex", s)) for s in seeds]
    out: dict[int, object] = {}

    def one(seed):
        plant = LinearPlant(drone.system, drone.W, "vertex", horizon=drone.horizon)
        out[seed] = simulate(controller, plant, seed=seed)

    threads = [threading.Thread(target=one, args=(s,)) for s in seeds]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for seed, ref in zip(seeds, sequential, strict=True):
        _same(ref, out[seed])


def test_a_nonlinear_callable_plant_is_driven_and_its_disturbance_recorded(controller, drone):
    A, B = drone.system.A, drone.system.B

    def with_drag(t, x, u, rng):  # the model plus a small quadratic drag on the velocity
        return A @ x + B @ u - np.array([0.0, 0.002 * x[1] * abs(x[1])])

    run = simulate(controller, CallablePlant(with_drag, drone.system), seed=0)
    assert run.states.shape == (drone.horizon + 1, 2)
    drag = run.states[1:] - run.states[:-1] @ A.T - run.inputs @ B.T
    np.testing.assert_allclose(run.disturbances, drag, atol=1e-12)
    assert run.disturbances[:, 1].any()


def test_measure_checks_the_instant_and_the_state(controller, drone):
    ctl = controller.fork()
    with pytest.raises(StmpcError, match="before start"):
        ctl.measure(0, drone.x0)
    d = ctl.start(drone.x0)
    with pytest.raises(StmpcError, match=f"t = {d.next_t}"):
        ctl.measure(d.next_t + 1, drone.x0)
    with pytest.raises(StmpcError, match="finite"):
        ctl.measure(d.next_t, np.array([np.nan, 0.0]))
    with pytest.raises(StmpcError, match="2 finite numbers"):
        ctl.start(np.zeros(3))


def test_a_lost_measurement_continues_the_last_plan(controller, drone):
    ctl = controller.fork()
    d0 = ctl.start(drone.x0)
    lost = ctl.measure(d0.next_t, None)
    assert lost.tau == 1 and lost.reason == "measurement_dropped"
    assert [e.kind for e in lost.events] == ["measurement_dropped"]


def test_baselines_are_controllers_with_the_same_interface(drone, controller):
    periodic = PeriodicController(drone, controller.settings,
                                  feasible_sets=controller.feasible_sets)
    d = periodic.start(drone.x0)
    assert d.tau == 1 and d.reason == "periodic"
    open_loop = OpenLoopController(drone, controller.settings,
                                   feasible_sets=controller.feasible_sets)
    d = open_loop.start(drone.x0)
    assert d.next_t == drone.horizon and d.inputs.shape == (drone.horizon, 1)
    run = simulate(periodic, LinearPlant(drone.system, drone.W, horizon=drone.horizon), seed=2)
    assert run.trigger_times == tuple(range(drone.horizon))


def test_an_observation_outside_the_belief_says_what_was_assumed(controller, drone):
    ctl = controller.fork()
    d = ctl.start(drone.x0)
    far = np.array([13.0, 0.0])  # not where any predicted piece of t = next_t lies
    d = ctl.measure(d.next_t, far)
    assert d.assumed is not None and "remaining set recomputed" in d.assumed
