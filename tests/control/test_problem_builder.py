"""Problems built in Python equal the same problem read from TOML, with the same errors."""

from __future__ import annotations

import numpy as np
import pytest

import stmpc
from stmpc.errors import ScenarioError


def _drone_in_python(**changes):
    args = dict(
        name="drone",
        system=stmpc.LinearSystem([[1.0, 0.5], [0.0, 1.0]], [[0.125], [0.5]],
                                  ("z", "vz"), ("u",)),
        X=stmpc.Box([0.0, -5.0], [100.0, 5.0]), U=stmpc.Box([-2.5], [2.5]),
        W=stmpc.Box([-0.05, -0.05], [0.05, 0.05]), x0=[6.0, 0.0], horizon=20,
        task="F[0,8] (z in [12,14])", cost=stmpc.Quadratic(),
    )
    args.update(changes)
    return stmpc.Problem(**args)


def test_a_python_problem_plans_like_its_toml_twin(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("""
name = "drone"
[system]
states = ["z", "vz"]
inputs = ["u"]
A = [[1.0, 0.5], [0.0, 1.0]]
B = [[0.125], [0.5]]
x0 = [6.0, 0.0]
[sets.X]
lower = [0.0, -5.0]
upper = [100.0, 5.0]
[sets.U]
lower = [-2.5]
upper = [2.5]
[sets.W]
lower = [-0.05, -0.05]
upper = [0.05, 0.05]
[task]
horizon = 20
spec = "F[0,8] (z in [12,14])"
""")
    from_file = stmpc.load_problem(path)
    built = _drone_in_python()
    assert built.model_hash() == from_file.model_hash()
    a = stmpc.plan(built, 0, built.x0, built.normal_form.all_indices, K=0.1)
    b = stmpc.plan(from_file, 0, from_file.x0, from_file.normal_form.all_indices, K=0.1)
    assert a.cost == pytest.approx(b.cost, abs=1e-12)


def test_a_pair_of_matrices_names_states_x1_to_xn():
    problem = _drone_in_python(system=([[1.0, 0.5], [0.0, 1.0]], [[0.125], [0.5]]),
                               task="F[0,8] (x1 in [12,14])")
    assert problem.state_names == ("x1", "x2")
    assert problem.system.input_names == ("u1",)


@pytest.mark.parametrize(("changes", "key", "words"), [
    ({"W": stmpc.Box([0.05, -0.05], [-0.05, 0.05])}, "sets.W", "empty"),
    ({"task": "F[0,8] (h in [12,14])"}, "task.spec", "h"),
    ({"x0": [200.0, 0.0]}, "system.x0", "X"),
    ({"U": "a box"}, "sets.U", "stmpc.Box"),
    ({"system": "A"}, "system", "pair"),
    ({"controller": {"K": -1}}, "controller.K", ">= 0"),
])
def test_errors_name_the_same_keys_as_the_file_loader(changes, key, words):
    with pytest.raises(ScenarioError) as err:
        _drone_in_python(**changes)
    assert err.value.key.startswith(key)
    assert words in str(err.value)


def test_polytope_and_l1_cost_entries():
    hexagon = stmpc.Polytope(
        [[np.cos(k * np.pi / 3), np.sin(k * np.pi / 3)] for k in range(6)], [0.05] * 6)
    problem = _drone_in_python(W=hexagon, cost=stmpc.L1([2.0]))
    assert problem.W.n_constraints == 6
    assert type(problem.cost).__name__ == "L1InputCost"
