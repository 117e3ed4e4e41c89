"""The closed loop warm-starts Problem 1 from its previous plan (DESIGN.md §4.1)."""

from __future__ import annotations

import numpy as np
import pytest

import stmpc.control.closed_loop as closed_loop
from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.planning import plan


@pytest.mark.parametrize("robust", [True, False])
def test_each_plan_is_seeded_with_the_last_feasible_plan(drone, tmp_path, monkeypatch, robust):
    calls = []

    def recording(scenario, t, x, indices, K, **kw):
        result = plan(scenario, t, x, indices, K, **kw)
        calls.append((t, kw.get("warm_start"), result, (scenario, t, x, indices, K, kw)))
        return result

    monkeypatch.setattr(closed_loop, "plan", recording)
    settings = drone.controller.__class__(K=0.05, T_max=5, robust_first_step=robust)
    run = SelfTriggeredController(drone, settings, cache_dir=tmp_path).run(
        RunOptions("uniform", 3))
    assert run.satisfied
    assert len(calls) >= 3 and calls[0][1] is None
    last = None
    for t, warm, result, _ in calls:
        assert warm is last, t
        if result.feasible:
            last = result
    # the seed changes nothing: the same instances solved cold have the same costs
    seeded = 0
    for _, warm, result, (scenario, t, x, indices, K, kw) in calls:
        if warm is None or not result.feasible:
            continue
        cold = plan(scenario, t, x, indices, K, **{**kw, "warm_start": None})
        np.testing.assert_allclose(result.cost, cold.cost, rtol=1e-7, atol=1e-10)
        seeded += 1
    assert seeded >= 2
