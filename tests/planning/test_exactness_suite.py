"""Exactness of every Problem 1 engine on random problems with up to six sub-tasks: the QP
branch and bound (quadratic costs), the LP branch and bound (L1 costs), SCIP and the HiGHS
brute force agree on the optimal cost within 1e-6 on feasible problems (and on infeasibility
in a few more). A few seeds run in the default suite, 220 feasible ones are marked slow."""

from __future__ import annotations

import numpy as np
import pytest
from brute_force import draw_instance, n_combinations
from plan_checks import assert_plan_invariants, rel_close
from random_problems import random_scenario

from stmpc.planning import PlannerSettings, plan
from stmpc.problem.cost import L1InputCost, QuadraticInputCost

MAX_COMBINATIONS = 1500


def draw_large(seed: int, feasible: bool = True):
    """A random problem with 2–6 sub-tasks (quadratic or L1 cost), ``(t, I, K)`` and the
    brute force's answer; with ``feasible`` only problems that have a solution."""

    def make(rng: np.random.Generator):
        cost = L1InputCost() if rng.random() < 0.35 else QuadraticInputCost()
        return random_scenario(rng, max_parts=6, cost=cost)

    return draw_instance(np.random.default_rng(10_000 + seed), make, MAX_COMBINATIONS, feasible)


def check(seed: int, feasible: bool = True) -> None:
    sc, t, indices, K, oracle = draw_large(seed, feasible)
    x = sc.x0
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


@pytest.mark.parametrize("seed", range(6))
def test_engines_agree_on_random_problems_feasible_or_not(seed):
    check(1000 + seed, feasible=False)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8, 228))
def test_engines_agree_on_220_large_random_problems(seed):
    check(seed)


def test_large_draws_cover_six_subtasks_and_both_costs():
    drawn = [draw_large(seed) for seed in range(40)]
    assert any(len(sc.task.parts) == 6 for sc, *_ in drawn)
    assert any(isinstance(sc.cost, L1InputCost) for sc, *_ in drawn)
    assert any(n_combinations(sc, t, idx) >= 100 for sc, t, idx, *_ in drawn)
    either = [draw_large(1000 + seed, feasible=False) for seed in range(6)]
    assert any(not np.isfinite(oracle.cost) for *_, oracle in either)
