"""Theorem 1 on the outer belief route (``reach/belief.py``; DESIGN.md §3.1, §5a).

Six states — three stacked double integrators, a target box in a window, a box to stay in —
take the outer (template, support-function) belief route under the default rule. Every run
of the default controller from ``x0`` and random points of ``𝔛_0^𝓘``, under uniform and vertex
disturbances, must satisfy the task with none of the events that mean a lost guarantee (on the
model no ``outside_belief``: every realised state lies in its predicted belief), checked by the
independent replay of ``guarantee_checks``. The shipped 3-D double integrator (also 6 states,
outer) is checked the same way in the slow suite.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from guarantee_checks import check_run, initial_states

from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.io.cache import load_or_compute
from stmpc.io.scenario_file import load_scenario, scenario_from_dict
from stmpc.reach.belief import belief_route

ROOT = Path(__file__).resolve().parents[2]


def _stacked(d: int = 3):
    A = np.kron(np.eye(d), [[1.0, 0.5], [0.0, 1.0]])
    B = np.kron(np.eye(d), [[0.125], [0.5]])
    names = [f"{kind}{i + 1}" for i in range(d) for kind in ("p", "v")]
    pos = names[0::2]
    target = " & ".join(f"{p} in [2,4]" for p in pos)
    stay = " & ".join(f"{p} in [-1,8]" for p in pos)
    return scenario_from_dict({
        "name": "stacked-6",
        "system": {"states": names, "inputs": [f"u{i + 1}" for i in range(d)],
                   "A": A.tolist(), "B": B.tolist(), "x0": [0.0] * (2 * d)},
        "sets": {"X": {"lower": [-2.0, -3.0] * d, "upper": [9.0, 3.0] * d},
                 "U": {"lower": [-1.5] * d, "upper": [1.5] * d},
                 "W": {"lower": [-0.03] * (2 * d), "upper": [0.03] * (2 * d)}},
        "task": {"horizon": 10, "spec": f"F[0,7] ({target}) & G[0,10] ({stay})",
                 "cost": "quadratic"},
        "controller": {"K": 0.05, "T_max": 5},
    }, "<stacked 6>")


def _check(scenario, tmp_path, model: str, runs: int, seed: int) -> list[float]:
    assert belief_route(scenario.system.A, scenario.system.B, scenario.W) == "outer"
    sets = load_or_compute(scenario, tmp_path)
    controller = SelfTriggeredController(scenario, feasible_sets=sets)
    starts = initial_states(scenario, sets, runs, np.random.default_rng(seed))
    failures, taus = [], []
    for k, x0 in enumerate(starts):
        run = controller.run(RunOptions(model, seed + k, x0=tuple(x0)))
        problems = check_run(scenario, controller.settings, run, x0)
        if problems:
            failures.append((k, problems))
        taus.append(run.mean_interval)
    assert not failures, f"{len(failures)} of {runs} runs fail: {failures[:3]}"
    return taus


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_guarantee_with_outer_beliefs_on_six_states(tmp_path, monkeypatch, model):
    monkeypatch.delenv("STMPC_BELIEF_ROUTE", raising=False)
    taus = _check(_stacked(), tmp_path, model, runs=12, seed=300)
    assert max(taus) > 1.0, "the trigger procedure never gave an interval above one step"


@pytest.mark.slow
@pytest.mark.parametrize("model", ["uniform", "vertex", "adversarial"])
def test_guarantee_with_outer_beliefs_slow(tmp_path, monkeypatch, model):
    monkeypatch.delenv("STMPC_BELIEF_ROUTE", raising=False)
    _check(_stacked(), tmp_path, model, runs=200, seed=400)
    _check(load_scenario(ROOT / "scenarios" / "double_integrator_3d.toml"), tmp_path, model,
           runs=50, seed=500)
