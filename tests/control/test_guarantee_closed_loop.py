"""Theorem 1 with the robust first step, as properties (DESIGN.md §3.3, §3.7, §3.9, §6).

From initial states inside ``𝔛_0^𝓘`` (the scenario's ``x0`` and random points of the set), under
``uniform``, ``vertex`` and ``adversarial`` disturbances in ``W``, every run of the default
controller satisfies the task: the robustness recomputed by an independent evaluator is
``≥ 0`` (not even ``−1e-13``), inputs stay in ``U``, states in ``X``, trigger gaps in
``[1, T_max]``, and none of the events that mean a lost guarantee occurs (no
``robust_step_infeasible``, ``unsafe_first_step``, ``violation``; on the model no
``outside_belief``: every realised state lies in its predicted belief).

Scenarios: the drone and the planar double integrator, and four made to stress the geometry
(``tests/data/guarantee/``): a non-invertible ``A`` with an octahedral ``W`` and an until with a
disjunctive hold region; an unstable ``A`` with hexagonal ``W`` and ``U``, a negated obstacle and a
disjunctive target touching another region; complex eigenvalues with a random-zonotope ``W``,
``T = 30`` and two targets touching at a face; an unstable complex pair in 3-D with a random
zonotope ``W``, a negation and a disjunctive ``G``.

The default suite runs ``DEFAULT_RUNS`` (100) runs per scenario and model on the shipped
scenarios and ``STRESS_RUNS`` (100) on each stress scenario (~0.04–0.2 s a run, plus 0.3–7 s
of feasible sets each); the ``slow`` suite runs
``SLOW_RUNS`` (1,000; ``STMPC_SLOW_RUNS`` overrides) of each.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from guarantee_checks import GUARANTEE_DATA, check_run, initial_states

from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.io.cache import load_or_compute
from stmpc.io.scenario_file import load_scenario

DEFAULT_RUNS = {"drone": 100, "planar": 100}
STRESS_RUNS = 100
SLOW_RUNS = int(os.environ.get("STMPC_SLOW_RUNS", "1000"))
MODELS = ("uniform", "vertex", "adversarial")
STRESS = ("chain_octahedron", "unstable_hexagon", "rotation_zonotope", "spiral_zonotope3")


@pytest.fixture(scope="module")
def controllers(tmp_path_factory):
    """One controller per scenario (feasible sets computed once into a temporary cache)."""
    cache = tmp_path_factory.mktemp("guarantee-cache")
    made = {}

    def get(name: str):
        if name not in made:
            path = (GUARANTEE_DATA / f"{name}.toml" if name in STRESS
                    else GUARANTEE_DATA.parents[2] / "scenarios" / f"{name}.toml")
            scenario = load_scenario(path)
            sets = load_or_compute(scenario, cache)
            made[name] = (SelfTriggeredController(scenario, feasible_sets=sets), sets)
        return made[name]

    return get


def _check_many(controllers, name: str, model: str, runs: int, seed: int) -> None:
    controller, sets = controllers(name)
    scenario = controller.scenario
    assert controller.settings.robust_first_step
    rng = np.random.default_rng(seed)
    starts = initial_states(scenario, sets, runs, rng)
    failures = []
    for k, x0 in enumerate(starts):
        run = controller.run(RunOptions(model, seed + k, x0=tuple(x0)))
        problems = check_run(scenario, controller.settings, run, x0)
        if problems:
            failures.append((k, x0.tolist(), problems))
    assert not failures, f"{len(failures)} of {runs} runs fail: {failures[:3]}"


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", ["drone", "planar"])
def test_guarantee_on_the_shipped_scenarios(controllers, name, model):
    _check_many(controllers, name, model, DEFAULT_RUNS[name], seed=1000)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", STRESS)
def test_guarantee_on_stress_scenarios(controllers, name, model):
    _check_many(controllers, name, model, STRESS_RUNS, seed=2000)


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", ["drone", "planar", *STRESS])
def test_guarantee_slow(request, controllers, name, model):
    """``SLOW_RUNS`` runs a scenario and model (about an hour in all on one core): selected by
    ``pytest -m slow`` or ``STMPC_SLOW=1``, skipped in a plain ``pytest`` run."""
    if "slow" not in (request.config.getoption("markexpr") or "") \
            and os.environ.get("STMPC_SLOW") != "1":
        pytest.skip("the 1,000-run suite runs with pytest -m slow (or STMPC_SLOW=1)")
    _check_many(controllers, name, model, SLOW_RUNS, seed=5000)


def test_planar_seed_950_keeps_the_robust_first_step(controllers):
    """Regression (issue 9): Problem 1 at K is infeasible at t = 4 while the state is in the
    sets; the relaxation keeps the robust first step and the run is satisfied."""
    controller, _ = controllers("planar")
    run = controller.run(RunOptions("vertex", 950))
    kinds = [e.kind for e in run.events]
    assert "infeasible" in kinds and "relaxed_margin" in kinds
    assert check_run(controller.scenario, controller.settings, run, controller.scenario.x0) == []


def test_adversarial_is_no_weaker_than_vertex(controllers):
    """The adversary drives the planar runs closer to the boundary than random vertices do."""
    controller, _ = controllers("planar")
    adversarial = controller.run(RunOptions("adversarial", 0)).robustness
    vertex = min(controller.run(RunOptions("vertex", s)).robustness for s in range(10))
    assert 0 <= adversarial <= vertex
