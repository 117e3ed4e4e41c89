"""An off-model plant (DESIGN.md §3.4) and solver faults: detected, recorded, recovered from."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.errors import SolverError


@pytest.fixture(scope="module")
def controller(drone, tmp_path_factory):
    settings = drone.controller.__class__(K=0.05, T_max=5)
    return SelfTriggeredController(drone, settings, cache_dir=tmp_path_factory.mktemp("c"))


def _after(run, kind):
    return [e.t for e in run.events if e.kind == kind]


def test_disturbances_past_w_are_detected_and_the_loop_recovers(controller):
    run = controller.run(RunOptions("vertex", 3, scale=4.0))
    outside = _after(run, "outside_belief")
    assert outside, "a disturbance four times W must leave the predicted pieces"
    assert run.states.shape == (21, 2) and run.inputs.shape == (20, 1)
    # After the first detection the controller keeps observing and re-planning.
    assert any(t > outside[0] for t in run.trigger_times)
    assert all(np.isfinite(run.states).all() for _ in [0])


def test_a_constant_bias_is_detected(controller):
    run = controller.run(RunOptions("zero", 0, bias=(0.12, 0.0)))
    assert _after(run, "outside_belief")
    assert len(run.trigger_times) > 1


def test_remaining_set_after_detection_comes_from_observations(controller, drone):
    observed = {0: drone.x0, 5: np.array([12.5, 0.0])}
    # Observed inside A1 at t = 5: F done, the G and U' still pending.
    assert controller.remaining_from_history(observed, 6) == frozenset({1, 2})
    # Not observed in A1: nothing is credited, whatever the truth was.
    assert controller.remaining_from_history({0: drone.x0}, 6) == frozenset({0, 1, 2})
    # G[0,8] ends at 8 whether observed or not.
    assert controller.remaining_from_history({0: drone.x0, 5: np.array([12.5, 0.0])}, 9) == \
        frozenset({2})


def test_a_dropped_measurement_applies_the_last_plan_one_more_step(drone, tmp_path):
    settings = drone.controller.__class__(K=0.3, T_max=5)
    controller = SelfTriggeredController(drone, settings, cache_dir=tmp_path)
    reference = controller.run(RunOptions("uniform", 1))
    assert reference.trigger_times[:2] == (0, 5)
    run = controller.run(RunOptions("uniform", 1, drop_measurements=(5,)))
    assert _after(run, "measurement_dropped") == [5]
    assert 5 not in run.trigger_times and run.trigger_times[1] == 6
    controller.start(drone.x0)
    first_plan, _ = controller._plan(0, drone.x0, drone.normal_form.all_indices)
    np.testing.assert_allclose(run.inputs[:6], first_plan[:6])  # the t = 0 plan through t = 5
    np.testing.assert_allclose(reference.inputs[:5], first_plan[:5])
    assert run.satisfied


def test_a_failing_cover_test_reads_unsafe_and_is_recorded(drone, tmp_path):
    settings = drone.controller.__class__(K=0.3, T_max=5)
    controller = SelfTriggeredController(drone, settings, cache_dir=tmp_path)

    def broken(*args, **kwargs):
        raise SolverError("injected LP failure")

    controller.backend.inner.is_covered = broken
    run = controller.run(RunOptions("uniform", 0))
    assert run.trigger_times == tuple(range(20))  # nothing is ever called safe: τ = 1
    assert _after(run, "numerical_fallback")
    assert run.satisfied  # the robust first step still protects every applied input


def _no_solution(status: str, message: str):
    from stmpc.planning.result import PlanResult

    def fake_plan(scenario, t, x, indices, K, **kwargs):
        N, m, n = scenario.horizon - t, scenario.system.m, scenario.system.n
        return PlanResult(status, np.full((N, m), np.nan), np.full((N + 1, n), np.nan),
                          np.nan, np.nan, np.nan, np.nan, 0.0, "bnb", 0, np.nan, message)

    return fake_plan


@pytest.mark.parametrize("status,kind", [("no_solution", "no_solution"),
                                         ("error", "solver_error")])
def test_no_usable_solution_falls_back_and_keeps_going(drone, tmp_path, monkeypatch, status,
                                                       kind):
    import stmpc.control.closed_loop as loop

    settings = drone.controller.__class__(K=0.05, T_max=5, robust_first_step=False)
    controller = SelfTriggeredController(drone, settings, cache_dir=tmp_path)
    monkeypatch.setattr(loop, "plan", _no_solution(status, "injected: SCIP error at node 3"))
    run = controller.run(RunOptions("uniform", 0))
    assert run.trigger_times == tuple(range(20))  # every instant observed (DESIGN.md §3.3)
    events = [e for e in run.events if e.kind == kind]
    assert len(events) == 20 and "SCIP error at node 3" in events[0].detail
    np.testing.assert_allclose(run.inputs, 0.0)  # the centre of U


@pytest.mark.parametrize("status", ["no_solution", "error", "infeasible"])
def test_without_a_solution_the_robust_first_step_is_kept(drone, tmp_path, monkeypatch, status):
    """DESIGN.md §3.3: no plan at all, yet every applied input is the sets' deepest step, so the
    task is still satisfied under vertex disturbances."""
    import stmpc.control.closed_loop as loop

    settings = drone.controller.__class__(K=0.05, T_max=5)
    controller = SelfTriggeredController(drone, settings, cache_dir=tmp_path)
    monkeypatch.setattr(loop, "plan", _no_solution(status, "injected failure"))
    for seed in range(3):
        run = controller.run(RunOptions("vertex", seed))
        kinds = {e.kind for e in run.events}
        assert "deepest_step" in kinds and "robust_step_infeasible" not in kinds
        assert "unsafe_first_step" not in kinds and "violation" not in kinds
        assert run.satisfied, (seed, run.robustness, run.events)
