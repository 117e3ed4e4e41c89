"""State costs (``Q``, the terminal weight on ``x_T``, a state reference) in Problem 1: the QP
branch and bound, SCIP and the HiGHS brute force agree within 1e-6 on random small problems
with random state costs (10 in the default suite, 120 marked slow); without state terms the
planner is unchanged; ``J`` is reported on the plan's states; the written model carries it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from brute_force import draw_instance
from plan_checks import assert_plan_invariants, rel_close
from random_problems import random_scenario

import stmpc
from stmpc.planning import PlannerSettings, plan
from stmpc.planning.cost_terms import hessian, input_hessian, linear_term, quadratic_form
from stmpc.planning.planner import planner_for
from stmpc.problem.cost import QuadraticInputCost

MAX_COMBINATIONS = 600


def random_psd(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random symmetric PSD ``(n, n)`` matrix of random rank ``1..n``."""
    L = rng.normal(size=(n, int(rng.integers(1, n + 1))))
    return rng.uniform(0.05, 2.0) * (L @ L.T) / L.shape[1]


def random_state_cost(rng: np.random.Generator, n: int, m: int, T: int) -> QuadraticInputCost:
    """``R`` random SPD (or ``I``), ``Q`` and/or the terminal weight, and a constant or
    per-instant reference (or none)."""
    R = None
    if rng.random() < 0.5:
        L = rng.normal(size=(m, m))
        R = L @ L.T + 0.2 * np.eye(m)
    which = rng.integers(3)
    Q = random_psd(rng, n) if which in (0, 2) else None
    P = random_psd(rng, n) if which in (1, 2) else None
    kind = rng.integers(3)
    ref = (None if kind == 0 else rng.uniform(-1.5, 1.5, size=n) if kind == 1
           else rng.uniform(-1.5, 1.5, size=(T + 1, n)))
    return QuadraticInputCost(R, Q, P, ref)


def draw(seed: int):
    """A random feasible problem with a random state cost, ``(t, I, K)`` and the oracle."""

    def make(rng: np.random.Generator):
        sc = random_scenario(rng, max_parts=4)
        return replace(sc, cost=random_state_cost(rng, sc.system.n, sc.system.m, sc.horizon))

    return draw_instance(np.random.default_rng(50_000 + seed), make, MAX_COMBINATIONS)


def check(seed: int) -> None:
    sc, t, indices, K, oracle = draw(seed)
    x = sc.x0
    bnb = plan(sc, t, x, indices, K, settings=PlannerSettings(solver="bnb"))
    scip = plan(sc, t, x, indices, K, settings=PlannerSettings(solver="scip"))
    for result in (bnb, scip):
        assert result.status == "optimal", result.message
        assert rel_close(result.cost, oracle.cost, rel=1e-6, abs_=1e-8), (
            result.solver, result.cost, oracle.cost)
    assert_plan_invariants(sc, t, x, indices, K, bnb)


@pytest.mark.parametrize("seed", range(10))
def test_engines_agree_with_state_costs(seed):
    check(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10, 130))
def test_engines_agree_with_state_costs_on_120_more(seed):
    check(seed)


def test_draws_cover_every_kind_of_state_term():
    costs = [draw(seed)[0].cost for seed in range(10)]
    assert any(c.Q is not None and c.terminal is None for c in costs)
    assert any(c.terminal is not None and c.Q is None for c in costs)
    assert any(c.reference is not None and np.ndim(c.reference) == 2 for c in costs)
    assert any(c.reference is not None and np.ndim(c.reference) == 1 for c in costs)


def test_condensed_form_is_J_of_the_rollout():
    rng = np.random.default_rng(3)
    sc = random_scenario(rng)
    cost = random_state_cost(rng, sc.system.n, sc.system.m, sc.horizon)
    sc = replace(sc, cost=cost)
    dyn = planner_for(sc).dynamics(1)
    x = rng.normal(size=sc.system.n)
    form = quadratic_form(cost, dyn, x)
    for _ in range(5):
        u = rng.normal(size=dyn.n_inputs)
        inputs = u.reshape(dyn.steps, sc.system.m)
        J = cost.evaluate(inputs, sc.system.simulate(x, inputs), start=1)
        assert np.isclose(form.value(u), J, rtol=1e-10, atol=1e-10)


# --------------------------------------------------------------------------- Q = 0 unchanged
DRONE_COSTS = {0.001: 0.814907, 0.03: 0.835976, 0.05: 0.851035, 0.15: 0.932803,
               0.3: 1.075678, 0.5: 1.303932}


@pytest.fixture(scope="module")
def drone():
    return stmpc.load_problem("scenarios/drone.toml")


def test_no_state_terms_keep_the_input_only_qp(drone):
    dyn = planner_for(drone).dynamics(0)
    H = hessian(drone.cost, dyn)
    np.testing.assert_array_equal(H, np.kron(np.eye(drone.horizon), 2 * np.eye(1)))
    np.testing.assert_array_equal(H, input_hessian(drone.cost, 1, drone.horizon))
    f, c = linear_term(drone.cost, dyn, drone.x0)
    assert not np.any(f) and c == 0.0


@pytest.mark.parametrize("K", sorted(DRONE_COSTS))
def test_drone_reference_costs_unchanged(drone, K):
    result = plan(drone, 0, drone.x0, drone.normal_form.all_indices, K)
    assert round(result.cost, 6) == DRONE_COSTS[K]


def test_zero_state_weights_give_the_input_only_optimum(drone):
    zero = replace(drone, cost=QuadraticInputCost(Q=np.zeros((2, 2)), terminal=np.zeros((2, 2)),
                                                  reference=np.array([13.0, 0.0])))
    everything = drone.normal_form.all_indices
    for solver in ("bnb", "scip"):
        a = plan(drone, 0, drone.x0, everything, 0.05, settings=PlannerSettings(solver=solver))
        b = plan(zero, 0, drone.x0, everything, 0.05, settings=PlannerSettings(solver=solver))
        assert rel_close(a.cost, b.cost, rel=1e-6), (solver, a.cost, b.cost)


def test_state_cost_changes_the_plan_towards_the_reference(drone):
    track = replace(drone, cost=QuadraticInputCost(Q=np.diag([1.0, 0.0]),
                                                   reference=np.array([14.0, 0.0])))
    everything = drone.normal_form.all_indices
    base = plan(drone, 0, drone.x0, everything, 0.05)
    tracked = plan(track, 0, drone.x0, everything, 0.05)
    assert tracked.status == "optimal"
    err = lambda r: float(np.sum((r.states[1:, 0] - 14.0) ** 2))  # noqa: E731
    assert err(tracked) < err(base)
    # the reported cost is J on the plan's states: inputs plus the tracking term
    assert np.isclose(tracked.cost, float(np.sum(tracked.inputs ** 2)) + err(tracked),
                      rtol=1e-12)
    # and the optimum: the input-only optimum costs more under this J
    assert tracked.cost <= track.cost.evaluate(base.inputs, base.states) + 1e-9


def test_written_model_has_the_state_cost(drone, tmp_path):
    pytest.importorskip("pyscipopt")
    from pyscipopt import Model

    from stmpc.planning.instance import instantiate
    from stmpc.planning.scip_adapter import write_model

    track = replace(drone, cost=QuadraticInputCost(Q=np.diag([0.1, 0.0]), terminal=np.eye(2),
                                                   reference=np.array([13.0, 0.0])))
    everything = track.normal_form.all_indices
    inst = instantiate(planner_for(track).rows(0, everything), track.x0, 0.05)
    path = write_model(inst, track.cost, tmp_path / "p1.cip")
    model = Model()
    model.hideOutput()
    model.readProblem(str(path))
    model.optimize()
    expected = plan(track, 0, track.x0, everything, 0.05).cost
    assert rel_close(model.getObjVal(), expected, rel=1e-5)


def test_l1_cost_has_no_state_terms():
    from stmpc.problem.cost import L1InputCost

    assert not L1InputCost().has_state_terms
    assert L1InputCost().evaluate(np.ones((2, 1)), np.zeros((3, 1))) == 2.0


def test_evaluate_needs_states_for_state_terms():
    cost = QuadraticInputCost(Q=np.eye(1))
    with pytest.raises(ValueError, match="needs them"):
        cost.evaluate(np.ones((2, 1)))
    # x_0 carries no weight; the terminal weight only when the last state is x_T
    P = QuadraticInputCost(Q=np.eye(1), terminal=2 * np.eye(1), reference=np.array([1.0]))
    x = np.array([[5.0], [2.0], [3.0]])
    assert P.evaluate(np.zeros((2, 1)), x) == 1.0 + 4.0 + 2 * 4.0
    assert P.evaluate(np.zeros((2, 1)), x, final=False) == 1.0 + 4.0


def test_state_cost_on_separable_node_qps_matches_the_joint_qp(monkeypatch):
    """The planar model's axes stay independent under a diagonal ``Q`` and terminal weight, so
    the node QPs are solved block by block with the linear term split between the blocks: the
    same optimum as with one joint QP per node."""
    from stmpc.planning import bnb, decomposed
    from stmpc.planning.decomposed import components

    planar = stmpc.load_problem("planar")
    n = planar.system.n
    track = replace(planar, cost=QuadraticInputCost(
        Q=np.diag(np.linspace(0.02, 0.08, n)), terminal=0.3 * np.eye(n),
        reference=planar.x0 + 0.5))
    everything = track.normal_form.all_indices
    dyn = planner_for(track).dynamics(0)
    assert len(components(hessian(track.cost, dyn), planner_for(track).rows(0, everything).A)) > 1
    a = plan(track, 0, track.x0, everything, 0.05, settings=PlannerSettings(solver="bnb"))
    monkeypatch.setattr(decomposed, "components", lambda H, A: [np.arange(H.shape[0])])
    bnb._WORKSPACES.clear()
    joint = replace(track)  # a new scenario object: a new planner, new workspaces
    b = plan(joint, 0, joint.x0, everything, 0.05, settings=PlannerSettings(solver="bnb"))
    assert a.status == b.status == "optimal"
    assert rel_close(a.cost, b.cost, rel=1e-9), (a.cost, b.cost)
    np.testing.assert_allclose(a.inputs, b.inputs, atol=1e-6)
