"""Feasible sets of coupled dynamics on the inner pre-image route (a chain of masses, the
scaling family of ``scripts/bench.py``): the route is taken, ``x0`` is inside, rollouts of the
sets' own one-step controller never violate the task, and closed-loop runs satisfy it under
uniform and vertex disturbances (DESIGN.md §3.1, §6)."""

from __future__ import annotations

import numpy as np
import pytest
from test_feasible_sets import _rollouts_from_the_sets

from chain_models import mass_chain
from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.io.scenario_file import scenario_from_dict
from stmpc.reach.feasible_sets import compute_feasible_sets, uses_inner_preimage


def _chain(d: int, horizon: int):
    """``d`` masses joined by springs and dampers (one force each, ZOH with dt = 0.5), one F on
    every position and one G, as the ``coupled`` family of the scaling bench."""
    n = 2 * d
    A, B = mass_chain(d)
    pos = [f"p{i + 1}" for i in range(d)]
    names = [f"{k}{i + 1}" for i in range(d) for k in ("p", "v")]
    box = lambda lo, hi: " & ".join(f"{p} in [{lo},{hi}]" for p in pos)  # noqa: E731
    return scenario_from_dict({
        "name": f"chain-{n}",
        "system": {"states": names, "inputs": [f"u{i + 1}" for i in range(d)],
                   "A": A.tolist(), "B": B.tolist(), "x0": [0.0] * n},
        "sets": {"X": {"lower": [-2.0 if s[0] == "p" else -3.0 for s in names],
                       "upper": [12.0 if s[0] == "p" else 3.0 for s in names]},
                 "U": {"lower": [-1.5] * d, "upper": [1.5] * d},
                 "W": {"lower": [-0.02] * n, "upper": [0.02] * n}},
        "task": {"horizon": horizon, "cost": "quadratic",
                 "spec": f"F[0,{horizon * 2 // 3}] ({box(2, 4)}) & G[0,{horizon}] ({box(-1, 11)})"},
        "controller": {"K": 0.05, "T_max": 5},
    })


@pytest.fixture(scope="module")
def chain4():
    scenario = _chain(2, 12)
    return scenario, compute_feasible_sets(scenario)


def test_coupled_chain_takes_the_inner_route_and_keeps_x0(chain4):
    scenario, sets = chain4
    assert uses_inner_preimage(scenario.system, scenario.U)
    assert sets.stats["inner_route"] == 1.0
    top = max(scenario.normal_form.remaining_sets(0), key=len)
    assert sets.contains(0, top, scenario.x0)


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_coupled_inner_sets_are_safe_by_rollouts(chain4, model):
    scenario, sets = chain4
    checked = _rollouts_from_the_sets(scenario, sets, (0, 4, 8), 4, model,
                                      np.random.default_rng(31))
    assert checked >= 3


@pytest.mark.slow  # ~15 s a run: the trigger procedure in 4-D coupled dynamics
@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_coupled_closed_loop_runs_satisfy_the_task(chain4, model):
    scenario, sets = chain4
    controller = SelfTriggeredController(scenario, feasible_sets=sets)
    for seed in range(3):
        run = controller.run(RunOptions(model, seed))
        assert run.satisfied and run.robustness >= 0.0, (model, seed)


@pytest.mark.parametrize("name", ["drone", "planar", "double_integrator_3d"])
def test_the_shipped_scenarios_stay_on_the_exact_route(name):
    from pathlib import Path

    from stmpc.io.scenario_file import load_scenario

    path = Path(__file__).resolve().parents[2] / "scenarios" / f"{name}.toml"
    scenario = load_scenario(path)
    assert not uses_inner_preimage(scenario.system, scenario.U)


def test_equal_members_are_pre_imaged_once(chain4, monkeypatch):
    """A member whose rows recur bit for bit at another ``(t, I)`` shares one pre-image: the
    recursion (``chain4``) asks for one pre-image per distinct content, and its sets equal
    those computed with one pre-image per member object."""
    from stmpc.geometry import inner_preimage
    from stmpc.reach import feasible_sets as fs

    scenario, shared = chain4
    asked: list[bytes] = []
    original = inner_preimage.preimage_inner

    def counting(S, *args, **kwargs):
        asked.append(S.A.tobytes() + S.b.tobytes())
        return original(S, *args, **kwargs)

    monkeypatch.setattr(fs.inner_preimage, "preimage_inner", counting)
    monkeypatch.setattr(fs, "_content_key", id)  # one pre-image per member object
    separate = fs.compute_feasible_sets(scenario)
    assert len(asked) > len(set(asked))  # the instance does repeat members
    assert shared.stats["preimages"] == len(set(asked))
    assert shared.members.keys() == separate.members.keys()
    for key, members in shared.members.items():
        for p, q in zip(members, separate.get(*key), strict=True):
            np.testing.assert_array_equal(p.A, q.A)
            np.testing.assert_array_equal(p.b, q.b)


def test_pruning_with_box_point_witnesses_keeps_the_same_members(monkeypatch):
    """``prune_contained`` skips a pair when a box point of one lies outside the other; the
    members kept equal those of the exact tests alone (witnesses disabled), on 4-D polytopes
    with nested, equal and overlapping ones."""
    from stmpc.geometry.polytope import HPolytope
    from stmpc.reach import feasible_sets as fs

    rng = np.random.default_rng(5)
    polytopes = []
    for _ in range(6):  # a box around a random centre cut by random rows, and a shrunk copy
        c = rng.uniform(-1.0, 1.0, size=4)
        N = rng.normal(size=(8, 4))
        N /= np.linalg.norm(N, axis=1)[:, None]
        A = np.vstack([N, np.eye(4), -np.eye(4)])
        b = np.concatenate([N @ c + rng.uniform(1.0, 1.6, 8), c + 2.0, 2.0 - c])
        polytopes += [HPolytope(A, b), HPolytope(A, b - 0.3)]
    polytopes.append(polytopes[0])  # the same object twice
    polytopes.append(HPolytope(polytopes[2].A.copy(), polytopes[2].b.copy()))  # an equal one
    with_witnesses = fs.prune_contained(polytopes, cache={})
    monkeypatch.setattr(fs, "WITNESS_MARGIN", np.inf)
    exact_only = fs.prune_contained(polytopes)
    assert [id(p) for p in with_witnesses] == [id(p) for p in exact_only]
    assert len(with_witnesses) <= 7  # the shrunk copies and the repeats are gone
