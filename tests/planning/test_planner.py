"""Problem 1 on the drone case study (DESIGN.md §4): reference costs, both solvers, an
independent brute force, the invariants of every answer, and the planner's behaviour."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from brute_force import brute_force
from plan_checks import assert_plan_invariants, rel_close

from stmpc.errors import SolverError
from stmpc.planning import L1InputCost, Planner, PlannerSettings, plan, planner_for
from stmpc.semantics.robustness import remaining_robustness_offset

REFERENCE = {0.001: 0.814907, 0.03: 0.835976, 0.05: 0.851035, 0.15: 0.932803,
             0.3: 1.075678, 0.5: 1.303932}
BNB = PlannerSettings(solver="bnb")
SCIP = PlannerSettings(solver="scip")


def all_of(sc):
    return sc.normal_form.all_indices


@pytest.mark.parametrize("K", sorted(REFERENCE))
def test_drone_bnb_matches_reference_and_brute_force(drone_scenario, K):
    sc = drone_scenario
    result = plan(sc, 0, sc.x0, all_of(sc), K, settings=BNB)
    assert result.status == "optimal" and result.solver == "bnb"
    assert rel_close(result.cost, REFERENCE[K])
    oracle = brute_force(sc, 0, sc.x0, all_of(sc), K, with_margin=False)
    assert rel_close(result.cost, oracle.cost)
    assert_plan_invariants(sc, 0, sc.x0, all_of(sc), K, result)
    assert np.isnan(result.max_robustness)


@pytest.mark.parametrize("K", sorted(REFERENCE))
def test_drone_scip_matches_bnb(drone_scenario, K):
    sc = drone_scenario
    scip = plan(sc, 0, sc.x0, all_of(sc), K, settings=SCIP)
    bnb = plan(sc, 0, sc.x0, all_of(sc), K, settings=BNB)
    assert scip.status == "optimal" and scip.solver == "scip"
    assert rel_close(scip.cost, bnb.cost)
    assert rel_close(scip.cost, REFERENCE[K])
    assert_plan_invariants(sc, 0, sc.x0, all_of(sc), K, scip)


def test_drone_from_the_scenario_file_gives_the_same_optimum(drone, drone_scenario):
    from_file = plan(drone, 0, drone.x0, all_of(drone), 0.15)
    from_ast = plan(drone_scenario, 0, drone_scenario.x0, all_of(drone_scenario), 0.15)
    assert rel_close(from_file.cost, from_ast.cost, rel=1e-12)


@pytest.mark.parametrize("settings", [BNB, SCIP], ids=["bnb", "scip"])
def test_infeasible_K_reports_the_largest_feasible_margin(drone_scenario, settings):
    sc = drone_scenario
    result = plan(sc, 0, sc.x0, all_of(sc), 1.2, settings=settings)
    assert result.status == "infeasible" and not result.feasible
    assert abs(result.max_robustness - 1.0) <= 1e-6
    # the returned inputs are those of the max-robustness solve: they reach margin ≈ 1.0
    assert result.inputs.shape == (20, 1) and np.all(np.isfinite(result.inputs))
    assert np.all(sc.U.contains(result.inputs, tol=1e-9))
    reached = remaining_robustness_offset(sc.normal_form, all_of(sc), result.states, 0,
                                          result.max_robustness)
    assert reached >= result.max_robustness - 1e-6
    # and K = 1.0 itself is feasible
    assert plan(sc, 0, sc.x0, all_of(sc), 1.0, settings=settings).feasible


def test_current_instant_needs_margin_zero_only(drone_scenario):
    """DESIGN.md §3.6: a state inside the F region but closer than K to its edge is the
    witness at t — at t = 8, the last instant of F[0,8], it is the only possible one."""
    sc = drone_scenario
    K, t = 0.3, 8
    indices = all_of(sc)
    inside = np.array([12.05, 0.0])
    result = plan(sc, t, inside, indices, K)
    assert result.status == "optimal"
    assert_plan_invariants(sc, t, inside, indices, K, result)
    assert rel_close(result.cost, brute_force(sc, t, inside, indices, K, with_margin=False).cost)
    # F costs nothing more there; just outside the region it can no longer be met
    assert rel_close(result.cost, plan(sc, t, inside, indices - {0}, K).cost, rel=1e-9)
    assert plan(sc, t, np.array([11.95, 0.0]), indices, K).status == "infeasible"
    # the same for G[0,8] z ∈ [5,15]: 0.05 above its edge at t is enough
    low = np.array([5.05, 0.0])
    assert plan(sc, 3, low, indices, K).status == "optimal"


def test_constant_G_violation_at_t_is_infeasible_and_margin_moves_to_t(drone_scenario):
    sc = drone_scenario
    x = np.array([4.9, 0.0])  # G[0,8] z ∈ [5,15] fails at t = 2 itself
    result = plan(sc, 2, x, all_of(sc), 0.1)
    assert result.status == "infeasible"
    assert "margin at t too" in result.message
    assert abs(result.max_robustness - (-0.1)) <= 1e-6  # z = 4.9 is 0.1 below 5


@pytest.mark.parametrize("t", [3, 7, 12, 16])
def test_later_instants_match_brute_force(drone_scenario, t):
    sc = drone_scenario
    rng = np.random.default_rng(100 + t)
    nominal = plan(sc, 0, sc.x0, all_of(sc), 0.15).states
    x = nominal[t] + rng.uniform(-0.05, 0.05, size=2)
    form = sc.normal_form
    indices = all_of(sc)
    for s in range(t):
        indices = form.update(indices, nominal[s], s)
    for K, solvers in ((0.05, (BNB, SCIP)), (0.3, (BNB,))):
        oracle = brute_force(sc, t, x, indices, K)
        for settings in solvers:
            result = plan(sc, t, x, indices, K, settings=settings)
            if np.isfinite(oracle.cost):
                assert result.status == "optimal"
                assert rel_close(result.cost, oracle.cost)
                assert_plan_invariants(sc, t, x, indices, K, result)
            else:
                assert result.status == "infeasible"
                assert rel_close(result.max_robustness, oracle.max_margin)


def test_first_input_choices_restrict_the_first_input(drone_scenario):
    sc = drone_scenario
    K = 0.15
    free = plan(sc, 0, sc.x0, all_of(sc), K)
    assert free.inputs[0, 0] > 0.5  # the unconstrained optimum climbs at once
    # one alternative: u_t <= 0.3
    capped = [[(np.array([[1.0]]), np.array([0.3]))]]
    # two alternatives: u_t in [-2.5, -2] or [0.1, 0.3]
    split = [[(np.array([[1.0], [-1.0]]), np.array([-2.0, 2.5])),
              (np.array([[1.0], [-1.0]]), np.array([0.3, -0.1]))]]
    for choices, solvers in ((capped, (BNB,)), (split, (BNB, SCIP))):
        oracle = brute_force(sc, 0, sc.x0, all_of(sc), K, choices, with_margin=False)
        for settings in solvers:
            result = plan(sc, 0, sc.x0, all_of(sc), K, first_input_choices=choices,
                          settings=settings)
            assert result.status == "optimal"
            assert rel_close(result.cost, oracle.cost)
            assert result.cost > free.cost
            u0 = result.inputs[0, 0]
            assert any(np.all(G @ [u0] <= g + 1e-8) for G, g in choices[0])
            assert_plan_invariants(sc, 0, sc.x0, all_of(sc), K, result)


def test_unreachable_first_input_choice_is_infeasible_and_ignored_by_max_robustness(
        drone_scenario):
    sc = drone_scenario
    choices = [[(np.array([[1.0]]), np.array([-3.0]))]]  # u_t <= -3: outside U
    result = plan(sc, 0, sc.x0, all_of(sc), 0.15, first_input_choices=choices)
    assert result.status == "infeasible"
    assert "ignores the first-input choices" in result.message
    assert abs(result.max_robustness - 1.0) <= 1e-6


def test_l1_cost_goes_through_the_lp_bnb_and_matches_scip_and_brute_force(drone_scenario):
    sc = replace(drone_scenario, cost=L1InputCost())
    K = 0.15
    result = plan(sc, 0, sc.x0, all_of(sc), K)
    assert result.solver == "bnb" and result.status == "optimal"
    oracle = brute_force(sc, 0, sc.x0, all_of(sc), K, with_margin=False)
    assert rel_close(result.cost, oracle.cost)
    assert_plan_invariants(sc, 0, sc.x0, all_of(sc), K, result)
    scip = plan(sc, 0, sc.x0, all_of(sc), K, settings=PlannerSettings(solver="scip"))
    assert scip.solver == "scip" and rel_close(scip.cost, oracle.cost)


def test_scip_time_limit_gives_incumbent_or_no_solution(drone_scenario):
    sc = drone_scenario
    result = plan(sc, 0, sc.x0, all_of(sc), 0.15,
                  settings=PlannerSettings(solver="scip", time_limit=0.02))
    assert result.status in ("time_limit", "no_solution", "optimal")
    if result.status == "no_solution":
        assert not result.feasible and np.all(np.isnan(result.inputs))
    else:
        assert_plan_invariants(sc, 0, sc.x0, all_of(sc), 0.15, result)


def test_bnb_time_limit_without_incumbent_is_no_solution(drone_scenario, monkeypatch):
    from stmpc.planning import bnb

    sc = drone_scenario
    monkeypatch.setattr(bnb, "_clock", lambda: float("inf"))
    result = plan(sc, 0, sc.x0, all_of(sc), 0.15, settings=BNB)
    assert result.status == "no_solution" and not result.feasible
    assert np.all(np.isnan(result.inputs)) and np.isnan(result.cost)


def test_scip_failure_is_reported_as_error(drone_scenario, monkeypatch):
    from stmpc.planning import scip_adapter

    def broken(*args, **kwargs):
        raise RuntimeError("simulated SCIP crash")

    monkeypatch.setattr(scip_adapter, "_solve", broken)
    result = plan(drone_scenario, 0, drone_scenario.x0, all_of(drone_scenario), 0.15,
                  settings=SCIP)
    assert result.status == "error" and not result.feasible
    assert "simulated SCIP crash" in result.message


def test_bnb_node_failure_is_reported_as_error(drone_scenario, monkeypatch):
    from stmpc.planning import daqp_adapter

    def broken(self, row_upper, warm=None):
        raise SolverError("DAQP failed on a node QP with exit flag -2")

    monkeypatch.setattr(daqp_adapter.RowSwitchedQP, "solve", broken)
    result = plan(drone_scenario, 0, drone_scenario.x0, all_of(drone_scenario), 0.15,
                  settings=BNB)
    assert result.status == "error" and "exit flag -2" in result.message


def test_last_instant_has_no_inputs(drone_scenario):
    sc = drone_scenario
    T = sc.horizon
    # at T only the U' can still be pending; x inside its witness region satisfies it
    result = plan(sc, T, np.array([14.0, 0.0]), frozenset({2}), 0.15)
    assert result.status == "optimal" and result.inputs.shape == (0, 1)
    assert result.states.shape == (1, 2) and result.cost == 0.0
    assert plan(sc, T, np.array([10.0, 0.0]), frozenset({2}), 0.15).status == "infeasible"


def test_invalid_arguments_raise(drone_scenario):
    sc = drone_scenario
    indices = all_of(sc)
    with pytest.raises(ValueError, match="instant"):
        plan(sc, 21, sc.x0, indices, 0.1)
    with pytest.raises(ValueError, match="finite numbers"):
        plan(sc, 0, np.array([1.0, 2.0, 3.0]), indices, 0.1)
    with pytest.raises(ValueError, match="not sub-tasks"):
        plan(sc, 0, sc.x0, frozenset({7}), 0.1)
    with pytest.raises(ValueError, match="K must be"):
        plan(sc, 0, sc.x0, indices, -0.1)
    with pytest.raises(ValueError, match="first-input choice 0"):  # 21 inputs, but N·m = 20
        plan(sc, 0, sc.x0, indices, 0.1,
             first_input_choices=[[(np.ones((1, 21)), np.ones(1))]])
    with pytest.raises(ValueError, match="first-input choice 0"):
        plan(sc, 0, sc.x0, indices, 0.1,
             first_input_choices=[[(np.ones((2, 1)), np.ones(1))]])
    with pytest.raises(ValueError, match="solver"):
        PlannerSettings(solver="gurobi")


def test_planner_is_cached_per_scenario_and_repeatable(drone_scenario):
    sc = drone_scenario
    assert planner_for(sc) is planner_for(sc)
    first = plan(sc, 0, sc.x0, all_of(sc), 0.05)
    again = Planner(sc).plan(0, sc.x0, all_of(sc), 0.05)
    np.testing.assert_array_equal(first.inputs, again.inputs)
    assert first.nodes == again.nodes


def test_failing_max_robustness_solve_keeps_the_infeasible_status(drone_scenario,
                                                                  monkeypatch):
    from stmpc.planning import planner as planner_module

    def broken(*args, **kwargs):
        raise SolverError("DAQP failed on a node QP with exit flag -4")

    monkeypatch.setattr(planner_module, "maximise_margin_bnb", broken)
    sc = drone_scenario
    result = plan(sc, 0, sc.x0, all_of(sc), 1.2, settings=BNB)
    assert result.status == "infeasible" and np.isnan(result.max_robustness)
    assert "max-robustness solve failed" in result.message
    assert np.all(np.isnan(result.inputs))
