"""Plan for the interval (DESIGN.md §3.10): off changes nothing; on, every run is satisfied, the
robust first step is kept, every interval-aware plan is within its budget of Problem 1's
optimum, and the samples do not grow on average."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

from stmpc import load_problem
from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.control.robust_step import satisfies
from stmpc.planning import plan
from stmpc.planning.planner import planner_for
from stmpc.planning.state_targets import disturbance_support, shrunk_by_reach, target_rows
from stmpc.tolerances import TARGET_MARGIN

_EVENT = re.compile(r"k = (\d+), tau (\d+) -> (\d+), cost (\S+) <= bound (\S+), J\* (\S+)")


@pytest.fixture(scope="module")
def drone():
    return load_problem("drone")


@pytest.fixture(scope="module")
def planar():
    return load_problem("planar")


def _controller(scenario, K, T_max=5, **interval):
    settings = replace(scenario.controller, K=K, T_max=T_max, **interval)
    return SelfTriggeredController(scenario, settings)


def _interval_events(run):
    out = []
    for event in run.events:
        if event.kind == "interval_plan":
            match = _EVENT.fullmatch(event.detail)
            assert match, event.detail
            k, tau0, tau = (int(g) for g in match.groups()[:3])
            cost, bound, j_star = (float(g) for g in match.groups()[3:])
            out.append((event.t, k, tau0, tau, cost, bound, j_star))
    return out


# --------------------------------------------------------------------------- off: nothing changes
def test_off_is_bit_identical(drone):
    default = _controller(drone, 0.05)
    off = _controller(drone, 0.05, interval_aware=False, interval_budget=0.7,
                      interval_budget_basis="run")
    assert default.interval_planner is None and off.interval_planner is None
    for disturbance in ("uniform", "vertex"):
        for seed in range(3):
            a = default.run(RunOptions(disturbance, seed))
            b = off.run(RunOptions(disturbance, seed))
            assert np.array_equal(a.states, b.states) and np.array_equal(a.inputs, b.inputs)
            assert (a.trigger_times, a.events, a.stop_reasons, a.remaining_sets, a.cost) == \
                (b.trigger_times, b.events, b.stop_reasons, b.remaining_sets, b.cost)


def test_inputs_rows_padded_to_more_inputs_give_the_same_plan(drone):
    """A first-input choice written on the first two inputs (zero columns for ``u_{t+1}``) is
    the same constraint: the generalised encoding must give the same plan."""
    c = _controller(drone, 0.05)
    x = np.asarray(drone.x0, dtype=float)
    indices = drone.normal_form.all_indices
    rows = c.robust.choices(0, x, drone.normal_form.update(indices, x, 0))
    padded = [(np.hstack([G, np.zeros_like(G)]), g) for G, g in rows]
    a = plan(drone, 0, x, indices, 0.05, first_input_choices=[rows])
    b = plan(drone, 0, x, indices, 0.05, first_input_choices=[padded])
    assert a.status == b.status == "optimal"
    np.testing.assert_allclose(a.inputs, b.inputs, atol=1e-9)
    with pytest.raises(ValueError, match="G must be"):
        plan(drone, 0, x, indices, 0.05, first_input_choices=[[(np.ones((1, 21)), np.ones(1))]])


# --------------------------------------------------------------------------- the state targets
def test_state_targets_hold_for_every_disturbance_sequence(drone):
    """Inputs meeting a target at step j keep x̂_j ⊕ E_j inside the polytope: checked at the
    vertices of W for every sequence of j vertices (the extreme points of E_j)."""
    from itertools import product

    from stmpc.geometry import ops
    from stmpc.geometry.polytope import HPolytope

    sys, W = drone.system, drone.W
    box = HPolytope(np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]]),
                    np.array([14.0, -12.0, 3.0, 3.0]))
    j = 3
    shrunk = shrunk_by_reach([box], sys.A, W, j, TARGET_MARGIN)
    assert len(shrunk) == 1
    x = np.array([10.0, 1.0])
    dyn = planner_for(drone).dynamics(4)
    (G, g), = target_rows(dyn, x, j, shrunk)
    assert G.shape == (4, j * sys.m)
    u = np.array([0.6, 0.2, -0.3])
    slack = g - G @ u
    V = ops.vertices(W)
    nominal = x.copy()
    for k in range(j):
        nominal = sys.A @ nominal + sys.B @ u[k:k + 1]
    worst = -np.inf
    for seq in product(range(len(V)), repeat=j):
        state = x.copy()
        for k, v in enumerate(seq):
            state = sys.A @ state + sys.B @ u[k:k + 1] + V[v]
        worst = max(worst, float(np.max(box.A @ state - box.b)))
    # the target's slack is the margin left after the worst disturbance sequence
    assert np.all(slack >= 0) == (worst <= -TARGET_MARGIN + 1e-12)
    np.testing.assert_allclose(
        disturbance_support(sys.A, W, box.A, j),
        [max(float(a @ sum(np.linalg.matrix_power(sys.A, i) @ V[s[i]] for i in range(j)))
             for s in product(range(len(V)), repeat=j)) for a in box.A])


# --------------------------------------------------------------------------- on: the guarantee
def _check_runs(scenario, controller, disturbances, seeds, eps, basis):
    samples, plans = [], 0
    for disturbance in disturbances:
        for seed in seeds:
            run = controller.run(RunOptions(disturbance, seed))
            assert run.satisfied, (scenario.name, disturbance, seed, run.events)
            # Problem 1 may be infeasible at K (then relaxed keeping the robust first step,
            # DESIGN.md §3.3); the step itself must never be lost
            assert not any(e.kind in ("violation", "unsafe_first_step", "robust_step_infeasible",
                                      "robust_step_unavailable") for e in run.events)
            samples.append(run.samples)
            for t, k, tau0, tau, cost, bound, j_star in _interval_events(run):
                plans += 1
                assert tau > tau0 and 2 <= k
                assert cost <= bound * (1 + 1e-9) + 1e-12
                if basis == "plan":
                    assert bound == pytest.approx((1 + eps) * j_star, rel=1e-12, abs=1e-15)
                _check_trigger(scenario, controller, run, t, j_star)
    return np.mean(samples), plans


def _check_trigger(scenario, controller, run, t, j_star):
    """J* is Problem 1's optimum with the robust first step at the trigger (re-solved here), and
    the applied first input keeps the robust first step."""
    x = run.states[t]
    indices = frozenset(run.remaining_sets[run.trigger_times.index(t)])
    first = controller.robust.choices(t, x, scenario.normal_form.update(indices, x, t))
    ref = plan(scenario, t, x, indices, controller.settings.K + TARGET_MARGIN,
               first_input_choices=[first])
    assert ref.feasible
    assert ref.cost == pytest.approx(j_star, rel=1e-6, abs=1e-9)
    assert satisfies(run.inputs[t], first)


@pytest.mark.parametrize("name,K,eps,basis", [
    ("planar", 0.15, 0.1, "plan"),
    ("drone", 0.05, 0.3, "run"),
    ("drone", 0.001, 0.1, "run"),
])
def test_interval_aware_runs_are_satisfied_and_within_budget(name, K, eps, basis, request):
    scenario = request.getfixturevalue(name)
    on = _controller(scenario, K, interval_aware=True, interval_budget=eps,
                     interval_budget_basis=basis)
    default = _controller(scenario, K)
    seeds = range(4)
    mean_on, plans = _check_runs(scenario, on, ("uniform", "vertex"), seeds, eps, basis)
    mean_default = np.mean([default.run(RunOptions(d, s)).samples
                            for d in ("uniform", "vertex") for s in seeds])
    assert plans > 0, "no interval-aware plan was chosen: the test checks nothing"
    assert mean_on <= mean_default


@pytest.mark.parametrize("name", ["drone", "planar"])
def test_interval_aware_under_the_adversary(name, request):
    scenario = request.getfixturevalue(name)
    on = _controller(scenario, 0.05, interval_aware=True, interval_budget=0.3,
                     interval_budget_basis="run")
    _check_runs(scenario, on, ("adversarial",), range(2), 0.3, "run")


def test_two_samples_at_T_max_10_with_the_sequence_targets(drone):
    """T_max = 10, a budget that admits the sequence-target plan at t = 0: the first interval
    is 10 (the default's is 7), every run is satisfied under every disturbance model, the
    robust first step is kept and every interval-aware plan is within its budget."""
    on = _controller(drone, 0.05, T_max=10, interval_aware=True, interval_budget=1.2,
                     interval_budget_basis="plan")
    default = _controller(drone, 0.05, T_max=10)
    assert default.run(RunOptions("uniform", 0)).trigger_times[:2] == (0, 7)
    mean, plans = _check_runs(drone, on, ("uniform", "vertex", "adversarial"), range(3), 1.2,
                              "plan")
    assert plans > 0 and mean <= 2.5
    for disturbance in ("uniform", "vertex"):
        run = on.run(RunOptions(disturbance, 1))
        assert run.trigger_times[:2] == (0, 10)
        assert any(t == 0 and k == 10 and tau == 10 for t, k, _, tau, *_ in
                   _interval_events(run))


def test_sequence_targets_are_necessary_for_the_interval(drone):
    """No plan earns τ = 10 at t = 0 for less than the schedule bound's floor, and the
    sequence-target plan the controller applies costs at least that much in its first 10
    inputs (the bound is a lower bound, the plan an upper one)."""
    from stmpc.control.interval_bound import interval_cost_bound

    indices = drone.normal_form.all_indices
    bound = interval_cost_bound(drone, 0, drone.x0, indices, 10, 0.05)
    on = _controller(drone, 0.05, T_max=10, interval_aware=True, interval_budget=1.2,
                     interval_budget_basis="plan")
    run = on.run(RunOptions("uniform", 0))
    assert run.trigger_times[:2] == (0, 10)
    applied = drone.cost.evaluate(np.asarray(run.inputs)[:10])
    assert 0.9 < bound.cost <= applied + 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("name,K", [("drone", 0.001), ("drone", 0.05), ("drone", 0.15),
                                    ("drone", 0.3), ("planar", 0.05), ("planar", 0.15),
                                    ("planar", 0.3)])
@pytest.mark.parametrize("eps,basis", [(0.05, "plan"), (0.1, "plan"), (0.3, "run")])
def test_interval_aware_property(name, K, eps, basis, request):
    # planar at K = 0.001 is left out: the default controller's belief prediction fails there
    # (an unbounded polyhedron in the Python backend's Minkowski sum), with or without §3.10
    scenario = request.getfixturevalue(name)
    on = _controller(scenario, K, interval_aware=True, interval_budget=eps,
                     interval_budget_basis=basis)
    _check_runs(scenario, on, ("uniform", "vertex", "adversarial"), range(10), eps, basis)


def test_settings_validated():
    from stmpc.errors import ScenarioError
    from stmpc.problem.validation import _controller as controller_table

    s = controller_table({"interval_aware": True, "interval_budget": 0.2,
                          "interval_budget_basis": "run"}, "controller")
    assert (s.interval_aware, s.interval_budget, s.interval_budget_basis) == (True, 0.2, "run")
    for bad in ({"interval_budget": -0.1}, {"interval_budget": float("inf")},
                {"interval_budget_basis": "total"}, {"interval_aware": 1}):
        with pytest.raises(ScenarioError):
            controller_table(bad, "controller")


def test_cell_key_distinguishes_interval_aware_runs():
    from stmpc.errors import StmpcError
    from stmpc.experiments.grid import Cell, Sweep, interval_aware_sweep, run_key

    plain = Cell(0.05, 5)
    aware = Cell(0.05, 5, interval_budget=0.1)
    run = Cell(0.05, 5, interval_budget=0.1, interval_basis="run")
    assert run_key("d", "h", plain, 0)[2] == "self_triggered"
    assert run_key("d", "h", aware, 0)[2] == "interval_aware(0.1)"
    assert run_key("d", "h", run, 0)[2] == "interval_aware(0.1,run)"
    assert aware.settings(plain.settings(load_problem("drone").controller)).interval_aware
    with pytest.raises(StmpcError):
        Cell(0.05, 5, mode="periodic", interval_budget=0.1)
    sweep = interval_aware_sweep(Sweep((plain, Cell(0.05, 1, "periodic")), (0,)), [0.05, 0.3])
    assert [c.key_mode for c in sweep.cells] == ["interval_aware(0.05)", "interval_aware(0.3)",
                                                 "periodic"]


def test_command_line_run_and_sweep(tmp_path, capsys):
    import json

    from stmpc.cli import EXIT_OK, main

    code = main(["run", "drone", "--K", "0.05", "--runs", "2", "--plan-for-interval",
                 "--interval-budget", "0.3", "--budget-basis", "run", "--json",
                 "--no-progress"])
    out = json.loads(capsys.readouterr().out)
    assert code == EXIT_OK
    c = out["controller"]
    assert (c["interval_aware"], c["interval_budget"], c["interval_budget_basis"]) == \
        (True, 0.3, "run")
    assert out["summary"]["samples_per_run"] == 4.0
    assert out["summary"]["events"].get("interval_plan", 0) > 0
    code = main(["sweep", "drone", "--K", "0.05", "--runs", "1", "--plan-for-interval",
                 "--interval-budget", "0.1,0.3", "--workers", "1", "--no-progress", "--json",
                 "--out", str(tmp_path / "ia.sqlite")])
    modes = {row["mode"] for row in json.loads(capsys.readouterr().out)["summary"]}
    # the basis defaults to the run's projected cost
    assert code == EXIT_OK and modes == {"interval_aware(0.1,run)", "interval_aware(0.3,run)"}
