"""Algorithm 1 end to end on the shipped scenarios (DESIGN.md §2, §3.3–3.8)."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.semantics.robustness import task_robustness


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


def test_large_margin_triggers_every_t_max(drone, cache):
    controller = SelfTriggeredController(drone, drone.controller.__class__(K=0.3, T_max=5),
                                         cache_dir=cache)
    run = controller.run(RunOptions("uniform", 0))
    assert run.trigger_times == (0, 5, 10, 15)
    assert run.satisfied and not run.events
    assert run.states.shape == (21, 2) and run.inputs.shape == (20, 1)
    np.testing.assert_allclose(
        run.states[1:], run.states[:-1] @ drone.system.A.T + run.inputs @ drone.system.B.T
        + run.disturbances, atol=1e-12)
    assert run.robustness == pytest.approx(task_robustness(drone.task, run.states))
    assert run.cost == pytest.approx(float((run.inputs ** 2).sum()))


@pytest.mark.parametrize("model", ["uniform", "vertex"])
@pytest.mark.parametrize("K,T_max", [(0.001, 5), (0.05, 10)])
def test_robust_first_step_always_satisfies(drone, cache, model, K, T_max):
    settings = drone.controller.__class__(K=K, T_max=T_max, robust_first_step=True)
    controller = SelfTriggeredController(drone, settings, cache_dir=cache)
    for seed in range(4):
        run = controller.run(RunOptions(model, seed))
        assert run.satisfied, (seed, run.robustness, run.events)
        assert not [e for e in run.events
                    if e.kind in ("infeasible", "violation", "unsafe_first_step")]
        assert run.trigger_times[0] == 0
        assert all(1 <= d <= T_max for d in run.intervals)


def test_paper_mode_runs_and_reports(drone, cache):
    settings = drone.controller.__class__(K=0.001, T_max=5, robust_first_step=False)
    controller = SelfTriggeredController(drone, settings, cache_dir=cache)
    for seed in range(3):
        run = controller.run(RunOptions("vertex", seed))
        # Theorem 1 needs Problem 1 feasible and every applied step safe; a run that loses the
        # task must show which of the two failed.
        flagged = any(e.kind in ("infeasible", "unsafe_first_step") for e in run.events)
        assert run.satisfied or flagged


def test_periodic_and_open_loop_baselines(drone, cache):
    settings = drone.controller.__class__(K=0.05, T_max=5)
    periodic = SelfTriggeredController(drone, settings, cache_dir=cache, mode="periodic")
    run = periodic.run(RunOptions("uniform", 1))
    assert run.trigger_times == tuple(range(20)) and run.satisfied
    open_loop = SelfTriggeredController(drone, settings, cache_dir=cache, mode="open_loop")
    run = open_loop.run(RunOptions("zero", 1))
    assert run.trigger_times == (0,) and run.satisfied
    assert np.allclose(run.disturbances, 0.0)


def test_same_seed_same_run(drone, cache):
    controller = SelfTriggeredController(drone, drone.controller.__class__(K=0.05, T_max=5),
                                         cache_dir=cache)
    a, b = controller.run(RunOptions("uniform", 7)), controller.run(RunOptions("uniform", 7))
    np.testing.assert_array_equal(a.states, b.states)
    assert a.trigger_times == b.trigger_times


def test_planar_closed_loop(planar, cache):
    controller = SelfTriggeredController(planar, planar.controller, cache_dir=cache)
    run = controller.run(RunOptions("uniform", 0))
    assert run.satisfied and run.samples < planar.horizon
