"""The branch and bound itself: exactness with nested disjunctions, pruning, the time limit,
and the max-margin search; the SCIP adapter's silence and its max-margin MILP."""

from __future__ import annotations

import numpy as np
import pytest
from brute_force import brute_force
from plan_checks import assert_plan_invariants, rel_close

from conftest import z_in
from stmpc.planning import PlannerSettings, bnb, plan, planner_for
from stmpc.planning.instance import instantiate
from stmpc.planning.scip_adapter import solve_scip
from stmpc.spec.ast import Always, Interval, Not, Or, Task, UntilPrime


def nested_scenario(drone_scenario):
    """The drone with a disjunctive keep region inside the U' and a ¬ inside a G."""
    from dataclasses import replace

    task = Task((
        UntilPrime(Interval(4, 6), Or((z_in(9, 12), z_in(2, 4))),
                   Or((z_in(10, 11), z_in(3, 3.5)))),
        Always(Interval(1, 3), Not(z_in(6.5, 7.5))),
    ))
    return replace(drone_scenario, task=task, horizon=7)


@pytest.mark.parametrize("K", [0.0, 0.1, 0.25])
def test_nested_disjunctions_match_brute_force(drone_scenario, K):
    sc = nested_scenario(drone_scenario)
    indices = sc.normal_form.all_indices
    oracle = brute_force(sc, 0, sc.x0, indices, K, with_margin=False)
    result = plan(sc, 0, sc.x0, indices, K, settings=PlannerSettings(solver="bnb"))
    assert np.isfinite(oracle.cost) and result.status == "optimal"
    assert rel_close(result.cost, oracle.cost)
    assert_plan_invariants(sc, 0, sc.x0, indices, K, result)
    scip = plan(sc, 0, sc.x0, indices, K, settings=PlannerSettings(solver="scip"))
    assert rel_close(scip.cost, oracle.cost)


def test_pruning_solves_fewer_qps_than_the_leaves(drone_scenario):
    sc = drone_scenario
    result = plan(sc, 0, sc.x0, sc.normal_form.all_indices, 0.15)
    # 6 x 9 = 54 witness pairs survive the constant checks; the search needs far fewer QPs
    assert result.nodes < 30


def drone_instance(sc, K):
    return instantiate(planner_for(sc).rows(0, sc.normal_form.all_indices), sc.x0, K)


def test_time_limit_after_an_incumbent_keeps_it(drone_scenario, monkeypatch):
    sc = drone_scenario
    inst = drone_instance(sc, 0.15)
    H = planner_for(sc).hessian(0)
    exact = bnb.solve_bnb(inst, H)
    # the clock ticks once per node: the first deadline at which an incumbent exists but the
    # search is not finished returns that incumbent (here already the optimum, found by the
    # first dive, but not yet proved: the gap is positive)
    outs = []
    for deadline in np.arange(0.5, exact.nodes + 0.5):
        ticks = iter(range(10**6))
        monkeypatch.setattr(bnb, "_clock", lambda ticks=ticks: float(next(ticks)))
        outs.append(bnb.solve_bnb(inst, H, deadline=float(deadline)))
    assert outs[0].status == "no_solution"
    out = next(o for o in outs if o.status != "no_solution")
    assert out.status == "time_limit"
    assert out.value >= exact.value * (1 - 1e-12) and out.nodes < exact.nodes
    assert 0.0 < out.gap < 1.0
    assert np.all(inst.A[inst.base_rows] @ out.u <= inst.beta[inst.base_rows] + 1e-9)
    # a deadline already past before the first node: no incumbent
    monkeypatch.setattr(bnb, "_clock", lambda: float("inf"))
    assert bnb.solve_bnb(inst, H, deadline=1.0).status == "no_solution"


def test_relative_gap_stops_early_but_stays_within_it(drone_scenario):
    sc = drone_scenario
    inst = drone_instance(sc, 0.05)
    H = planner_for(sc).hessian(0)
    exact = bnb.solve_bnb(inst, H)
    loose = bnb.solve_bnb(inst, H, gap=0.2)
    assert loose.status == "optimal" and loose.nodes <= exact.nodes
    assert exact.value <= loose.value <= exact.value / (1 - 0.2) + 1e-12


def test_max_margin_search_equals_scip_milp(drone_scenario):
    sc = drone_scenario
    for t, x in ((0, sc.x0), (6, np.array([10.5, 1.0]))):
        form = sc.normal_form
        indices = form.all_indices
        inst = instantiate(planner_for(sc).rows(t, indices), x, None)
        ours = bnb.maximise_margin_bnb(inst)
        theirs = solve_scip(inst, None)
        assert ours.status == theirs.status == "optimal"
        assert rel_close(ours.value, theirs.objective, abs_=1e-8)
        assert rel_close(ours.value, brute_force(sc, t, x, indices, 0.0).max_margin, abs_=1e-8)


def test_scip_prints_nothing_unless_verbose(drone_scenario, capfd):
    sc = drone_scenario
    plan(sc, 12, np.array([13.5, 0.0]), frozenset({2}), 0.1,
         settings=PlannerSettings(solver="scip"))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_warm_start_from_the_previous_plan_keeps_the_optimum(drone_scenario):
    from stmpc.planning.planner import shifted_guess

    sc = drone_scenario
    indices = sc.normal_form.all_indices
    first = plan(sc, 0, sc.x0, indices, 0.15)
    x2 = first.states[2] + np.array([0.03, -0.02])
    cold = plan(sc, 2, x2, indices, 0.15)
    warm = plan(sc, 2, x2, indices, 0.15, warm_start=first)
    assert cold.status == warm.status == "optimal"
    assert rel_close(warm.cost, cold.cost, abs_=1e-10)
    assert_plan_invariants(sc, 2, x2, indices, 0.15, warm)
    assert shifted_guess(first, sc.horizon - 2).shape == ((sc.horizon - 2) * sc.system.m,)
    assert shifted_guess(cold, sc.horizon) is None  # shorter than the new horizon


@pytest.mark.parametrize("guess_kind", ["far", "zeros", "wrong_length"])
def test_any_guess_leaves_the_optimum_unchanged(drone_scenario, guess_kind):
    sc = drone_scenario
    inst = drone_instance(sc, 0.15)
    H = planner_for(sc).hessian(0)
    exact = bnb.solve_bnb(inst, H)
    d = inst.n_vars
    guess = {"far": np.full(d, 2.5), "zeros": np.zeros(d), "wrong_length": np.zeros(d + 1)}
    seeded = bnb.solve_bnb(inst, H, guess=guess[guess_kind])
    assert seeded.status == "optimal"
    assert rel_close(seeded.value, exact.value, abs_=1e-12)
