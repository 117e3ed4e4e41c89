"""Exactness of every Problem 1 engine on random problems with up to six sub-tasks: the QP
branch and bound (quadratic costs), the LP branch and bound (L1 costs), SCIP and the HiGHS
brute force agree on the optimal cost within 1e-6 (or on infeasibility). A few seeds run in
the default suite, 220 under ``-m slow``."""

from __future__ import annotations

import numpy as np
import pytest
from brute_force import brute_force, n_combinations
from plan_checks import assert_plan_invariants, rel_close
from random_problems import random_scenario

from stmpc.planning import PlannerSettings, plan
from stmpc.planning.cost import L1InputCost, QuadraticInputCost

MAX_COMBINATIONS = 1500


def draw_large(seed: int):
    """A random problem with 2–6 sub-tasks (quadratic or L1 cost), ``(t, I, K)``."""
    rng = np.random.default_rng(10_000 + seed)
    while True:
        cost = L1InputCost() if rng.random() < 0.35 else QuadraticInputCost()
        sc = random_scenario(rng, max_parts=6, cost=cost)
        t = int(rng.integers(0, 2))
        form = sc.normal_form
        indices = form.all_indices - form.before(t)
        K = float(rng.choice([0.0, 0.05, 0.2]))
        if n_combinations(sc, t, indices) <= MAX_COMBINATIONS:
            return sc, t, indices, K


def check(seed: int) -> None:
    sc, t, indices, K = draw_large(seed)
    x = sc.x0
    oracle = brute_force(sc, t, x, indices, K, with_margin=False)
    bnb = plan(sc, t, x, indices, K, settings=PlannerSettings(solver="bnb"))
    scip = plan(sc, t, x, indices, K, settings=PlannerSettings(solver="scip"))
    assert bnb.solver == "bnb"
    if np.isfinite(oracle.cost):
        for result in (bnb, scip):
            assert result.status == "optimal", result.message
            assert rel_close(result.cost, oracle.cost, rel=1e-6, abs_=1e-8), (
                result.solver, result.cost, oracle.cost)
        # SCIP's rows hold to its feastol (1e-8), the invariants check 1e-9: bnb only
        assert_plan_invariants(sc, t, x, indices, K, bnb)
    else:
        assert bnb.status == scip.status == "infeasible"


@pytest.mark.parametrize("seed", range(8))
def test_engines_agree_on_a_few_large_random_problems(seed):
    check(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8, 228))
def test_engines_agree_on_220_large_random_problems(seed):
    check(seed)


def test_large_draws_cover_six_subtasks_and_both_costs():
    drawn = [draw_large(seed) for seed in range(40)]
    assert any(len(sc.normal_form.subtasks) >= 6 for sc, *_ in drawn)
    assert any(isinstance(sc.cost, L1InputCost) for sc, *_ in drawn)
    assert any(n_combinations(sc, t, idx) >= 300 for sc, t, idx, _ in drawn)
