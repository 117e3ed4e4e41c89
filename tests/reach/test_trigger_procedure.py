"""The trigger-time procedure (Proc. 1, DESIGN.md §2, §3.5)."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.io.cache import load_or_compute
from stmpc.planning import plan
from stmpc.reach.backends import make_backend
from stmpc.reach.task_geometry import TaskGeometry
from stmpc.reach.trigger import TriggerContext, is_determinate, is_safe, trigger_time


@pytest.fixture(scope="module")
def drone_context(drone, tmp_path_factory):
    sets = load_or_compute(drone, tmp_path_factory.mktemp("cache"))
    system = drone.system
    backend = make_backend("python", system.A, system.B, drone.W)
    return TriggerContext(backend, TaskGeometry(drone.normal_form), sets, system.A, system.B,
                          drone.W)


@pytest.mark.parametrize("K,T_max", [(0.3, 5), (0.05, 5), (0.001, 10), (0.3, 10)])
def test_interval_is_the_last_safe_and_determinate_step(drone, drone_context, K, T_max):
    form = drone.normal_form
    result = plan(drone, 0, drone.x0, form.all_indices, K)
    assert result.feasible
    trig = trigger_time(0, drone.x0, form.all_indices, result.inputs, drone_context, T_max,
                        form.horizon)
    assert 1 <= trig.tau <= T_max
    # Re-check the definition on the returned predictions.
    for k, belief in enumerate(trig.beliefs, start=1):
        safe = is_safe(belief, k, drone_context)
        if k <= trig.tau:
            assert safe or trig.tau == 1
        if k == trig.tau and safe:
            assert is_determinate(belief, k, drone_context)
        if trig.reason == "unsafe" and k == trig.unsafe_at:
            assert not safe
    assert trig.belief is trig.beliefs[trig.tau - 1]
    later_ok = [k for k in range(trig.tau + 1, len(trig.beliefs) + 1)
                if is_safe(trig.beliefs[k - 1], k, drone_context)
                and is_determinate(trig.beliefs[k - 1], k, drone_context)]
    if trig.reason != "unsafe":
        assert not later_ok


def test_large_margin_runs_to_t_max(drone, drone_context):
    # The paper: with K = 0.3 the controller triggers every T_max instants.
    form = drone.normal_form
    result = plan(drone, 0, drone.x0, form.all_indices, 0.3)
    trig = trigger_time(0, drone.x0, form.all_indices, result.inputs, drone_context, 5,
                        form.horizon)
    assert trig.tau == 5 and trig.reason == "T_max"


def test_interval_never_passes_the_horizon(drone, drone_context):
    form = drone.normal_form
    x = np.array([14.0, 0.0])
    indices = frozenset({2})
    result = plan(drone, 18, x, indices, 0.05)
    assert result.feasible
    trig = trigger_time(18, x, indices, result.inputs, drone_context, 10, form.horizon)
    assert trig.tau <= 2 and len(trig.beliefs) <= 2


def test_unsafe_inputs_stop_at_the_first_unsafe_step(drone, drone_context):
    form = drone.normal_form
    inputs = np.full((20, 1), -2.5)  # dive: leaves the G[0,8] band z >= 5 quickly
    trig = trigger_time(0, drone.x0, form.all_indices, inputs, drone_context, 5, form.horizon)
    assert trig.reason == "unsafe" and trig.unsafe_at == 1 and trig.tau == 1


def test_straddling_the_f_region_is_indeterminate(drone, drone_context):
    # Heading across A1 = [12, 14] slowly: pieces that did and did not visit A1 overlap.
    form = drone.normal_form
    x = np.array([11.9, 0.2])
    indices = frozenset({0, 1, 2})
    inputs = np.zeros((17, 1))
    trig = trigger_time(3, x, indices, inputs, drone_context, 5, form.horizon)
    kinds = {p.indices for b in trig.beliefs for p in b}
    assert frozenset({1, 2}) in kinds and frozenset({0, 1, 2}) in kinds
    assert trig.indeterminate, "overlapping pieces with different futures must be indeterminate"
