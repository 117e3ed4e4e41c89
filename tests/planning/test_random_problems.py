"""Problem 1 on small random systems and tasks: bnb, SCIP and the HiGHS brute force agree on
the optimum (or on infeasibility and the largest feasible margin)."""

from __future__ import annotations

import numpy as np
import pytest
from brute_force import brute_force, n_combinations
from plan_checks import assert_plan_invariants, rel_close
from random_problems import random_scenario

from stmpc.planning import PlannerSettings, plan

MAX_COMBINATIONS = 600


def draw(seed: int):
    """A random problem whose brute force stays small, and ``(t, I, K)`` to solve it at."""
    rng = np.random.default_rng(seed)
    while True:
        sc = random_scenario(rng)
        t = int(rng.integers(0, 2))
        form = sc.normal_form
        indices = form.all_indices - form.before(t)
        pending = form.pending_until(indices, t)
        if pending and rng.random() < 0.3:  # sometimes a U' is already done
            indices = indices - {pending[0]}
        K = float(rng.choice([0.0, 0.05, 0.2]))
        if n_combinations(sc, t, indices) <= MAX_COMBINATIONS:
            return sc, t, indices, K


@pytest.mark.parametrize("seed", range(30))
def test_bnb_scip_and_brute_force_agree(seed):
    sc, t, indices, K = draw(seed)
    x = sc.x0
    oracle = brute_force(sc, t, x, indices, K)
    bnb = plan(sc, t, x, indices, K, settings=PlannerSettings(solver="bnb"))
    scip = plan(sc, t, x, indices, K, settings=PlannerSettings(solver="scip"))
    if np.isfinite(oracle.cost):
        for result in (bnb, scip):
            assert result.status == "optimal", result.message
            assert rel_close(result.cost, oracle.cost, abs_=1e-8)
            assert_plan_invariants(sc, t, x, indices, K, result)
    else:
        for result in (bnb, scip):
            assert result.status == "infeasible"
        if np.isfinite(oracle.max_margin):
            assert rel_close(bnb.max_robustness, oracle.max_margin, abs_=1e-8)
            assert rel_close(scip.max_robustness, oracle.max_margin, abs_=1e-8)
            assert oracle.max_margin < K + 1e-9
        else:  # no combination holds at t with margin 0: the margin is applied at t too
            assert "margin at t too" in bnb.message
            assert rel_close(bnb.max_robustness, scip.max_robustness, abs_=1e-8)


def test_random_problems_cover_the_interesting_cases():
    """The seeds above include feasible and infeasible problems, disjunctions inside state
    formulae, non-box input sets, several states and inputs, and t > 0."""
    drawn = [draw(seed) for seed in range(30)]
    feasible = [np.isfinite(brute_force(sc, t, sc.x0, idx, K, with_margin=False).cost)
                for sc, t, idx, K in drawn]
    assert 8 <= sum(feasible) <= 26
    assert any(n_combinations(sc, t, idx) >= 50 for sc, t, idx, _ in drawn)
    assert any(sc.U.n_constraints == 4 and sc.system.m == 2 for sc, *_ in drawn)
    assert {sc.system.n for sc, *_ in drawn} == {1, 2, 3}
    assert any(t == 1 for _, t, _, _ in drawn)
    assert any(any(len(sc.normal_form.keep_region(i).disjuncts) > 1
                   or (s.kind == "U" and len(sc.normal_form.reach_region(i).disjuncts) > 1)
                   for i, s in enumerate(sc.normal_form.subtasks)) for sc, *_ in drawn)
