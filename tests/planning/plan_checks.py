"""Test-only checks shared by the planning tests."""

from __future__ import annotations

import numpy as np

from stmpc.planning.result import PlanResult
from stmpc.problem.scenario import Scenario
from stmpc.semantics.robustness import remaining_robustness, remaining_robustness_offset


def assert_plan_invariants(sc: Scenario, t: int, x: np.ndarray, indices: frozenset[int],
                           K: float, result: PlanResult) -> None:
    """What every feasible answer must satisfy: shapes, rollout, ``U``, ``X``, the margin,
    and the reported robustness values recomputed by the semantics module."""
    N, m, n = sc.horizon - t, sc.system.m, sc.system.n
    assert result.inputs.shape == (N, m)
    assert result.states.shape == (N + 1, n)
    assert result.feasible
    np.testing.assert_allclose(result.states, sc.system.simulate(x, result.inputs),
                               rtol=0, atol=1e-9)
    if N:
        assert np.all(sc.U.contains(result.inputs, tol=1e-9))
        assert np.all(sc.X.contains(result.states[1:], tol=1e-9))
    assert result.margin_robustness >= K - 1e-7
    rob = remaining_robustness(sc.normal_form, indices, result.states, t)
    margin = remaining_robustness_offset(sc.normal_form, indices, result.states, t, K)
    assert result.robustness == rob
    assert result.margin_robustness == margin
    J = sc.cost.evaluate(result.inputs, sc.system.simulate(x, result.inputs), start=t)
    assert np.isclose(result.cost, J, rtol=1e-12, atol=1e-14)


def rel_close(a: float, b: float, rel: float = 1e-6, abs_: float = 1e-9) -> bool:
    """``|a − b| ≤ rel·max(|a|, |b|) + abs_``."""
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_
