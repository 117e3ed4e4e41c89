"""The state terms of a quadratic cost in the scenario format (``task.cost.Q``, ``terminal``,
``reference``) and in ``stmpc.Quadratic``: the accepted forms, and every malformed entry on its
dotted key, the same from a file and from Python."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

import stmpc
from stmpc.errors import ScenarioError
from stmpc.io.scenario_file import scenario_from_dict, tomllib
from stmpc.problem.cost import QuadraticInputCost, cost_key

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
DRONE = tomllib.loads((SCENARIOS / "drone.toml").read_text())


def with_cost(cost) -> dict:
    data = copy.deepcopy(DRONE)
    data["task"]["cost"] = cost
    return data


def drone_problem(cost):
    d = DRONE
    return stmpc.Problem(
        name="drone", system=stmpc.LinearSystem(d["system"]["A"], d["system"]["B"],
                                                ("z", "vz"), ("u",)),
        X=stmpc.Box(**d["sets"]["X"]), U=stmpc.Box(**d["sets"]["U"]),
        W=stmpc.Box(**d["sets"]["W"]), x0=d["system"]["x0"], horizon=d["task"]["horizon"],
        task=d["task"]["spec"], cost=cost)


@pytest.mark.parametrize(("entry", "Q", "P"), [
    ({"Q": 0.5}, 0.5 * np.eye(2), None),
    ({"Q": [1.0, 0.0]}, np.diag([1.0, 0.0]), None),
    ({"Q": [[2.0, 1.0], [1.0, 2.0]]}, np.array([[2.0, 1.0], [1.0, 2.0]]), None),
    ({"terminal": [3.0, 1.0]}, None, np.diag([3.0, 1.0])),
    ({"Q": 0, "terminal": 1}, np.zeros((2, 2)), np.eye(2)),
])
def test_state_weight_forms(entry, Q, P):
    cost = scenario_from_dict(with_cost({"type": "quadratic", **entry})).cost
    assert isinstance(cost, QuadraticInputCost) and cost.has_state_terms
    for got, want in ((cost.Q, Q), (cost.terminal, P)):
        if want is None:
            assert got is None
        else:
            np.testing.assert_array_equal(got, want)


def test_constant_and_per_instant_references():
    const = scenario_from_dict(with_cost({"type": "quadratic", "Q": 1.0,
                                          "reference": [13.0, 0.0]})).cost
    np.testing.assert_array_equal(const.reference_at(2, np.array([0, 20])),
                                  [[13.0, 0.0], [13.0, 0.0]])
    rows = [[float(k), 0.0] for k in range(21)]
    varying = scenario_from_dict(with_cost({"type": "quadratic", "terminal": 1.0,
                                            "reference": rows})).cost
    np.testing.assert_array_equal(varying.reference_at(2, np.array([3, 20])),
                                  [[3.0, 0.0], [20.0, 0.0]])


@pytest.mark.parametrize(("entry", "key", "words"), [
    ({"type": "quadratic", "Q": [[1.0, 2.0], [0.0, 1.0]]}, "task.cost.Q", "must be symmetric"),
    ({"type": "quadratic", "Q": [[1.0, 2.0], [2.0, 1.0]]}, "task.cost.Q",
     "must be positive semidefinite (smallest eigenvalue -1)"),
    ({"type": "quadratic", "Q": -1.0}, "task.cost.Q", "positive semidefinite"),
    ({"type": "quadratic", "Q": [1.0]}, "task.cost.Q",
     "expected a list of 2 numbers (the diagonal, one per state z, vz), got 1 numbers"),
    ({"type": "quadratic", "Q": [[1.0, 0.0]]}, "task.cost.Q", "expected a 2x2 matrix"),
    ({"type": "quadratic", "Q": [[1.0, "a"], [0.0, 1.0]]}, "task.cost.Q[0][1]",
     "expected a number, got a string"),
    ({"type": "quadratic", "Q": True}, "task.cost.Q", "expected a 2x2 matrix"),
    ({"type": "quadratic", "terminal": [[1.0, 0.0], [0.0, -2.0]]}, "task.cost.terminal",
     "positive semidefinite"),
    ({"type": "quadratic", "reference": [1.0, 0.0]}, "task.cost.reference",
     "a reference needs a state weight: give task.cost.Q or task.cost.terminal too"),
    ({"type": "quadratic", "Q": 1.0, "reference": [1.0]}, "task.cost.reference",
     "expected a list of 2 numbers (one per state z, vz; or 21 rows"),
    ({"type": "quadratic", "Q": 1.0, "reference": [[1.0, 0.0]] * 20}, "task.cost.reference",
     "expected a 21x2 matrix as a list of 21 rows (one row per instant 0..20"),
    ({"type": "quadratic", "Q": 1.0, "referense": [1.0, 0.0]}, "task.cost.referense",
     "did you mean 'reference'?"),
    ({"type": "l1", "Q": 1.0}, "task.cost.Q", "an l1 cost weighs the inputs only"),
    ({"type": "l1", "reference": [1.0, 0.0]}, "task.cost.reference", "type = \"quadratic\""),
])
def test_malformed_state_terms_name_their_key(entry, key, words):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict(with_cost(entry))
    assert err.value.key == key
    assert words in str(err.value)
    # the Python builder goes through the same validation
    if entry["type"] == "quadratic" and "referense" not in entry:
        fields = {k: v for k, v in entry.items() if k != "type"}
        with pytest.raises(ScenarioError) as again:
            drone_problem(stmpc.Quadratic(**fields))
        assert again.value.key == key and str(again.value) == str(err.value)


def test_builder_equals_the_file_entry():
    entry = {"type": "quadratic", "R": [[2.0]], "Q": [0.1, 0.0], "terminal": 1.0,
             "reference": [13.0, 0.0]}
    from_file = scenario_from_dict(with_cost(entry)).cost
    built = drone_problem(stmpc.Quadratic(R=[[2.0]], Q=np.array([0.1, 0.0]), terminal=1.0,
                                          reference=(13.0, 0.0))).cost
    assert cost_key(built) == cost_key(from_file)
    assert stmpc.Quadratic().to_entry() == "quadratic"


def test_state_terms_change_the_sweep_key_not_the_model_hash():
    from stmpc.experiments.grid import config_hash

    plain = scenario_from_dict(copy.deepcopy(DRONE))
    tracked = scenario_from_dict(with_cost({"type": "quadratic", "Q": 1.0,
                                            "reference": [13.0, 0.0]}))
    other = scenario_from_dict(with_cost({"type": "quadratic", "Q": 1.0,
                                          "reference": [12.0, 0.0]}))
    assert plain.model_hash() == tracked.model_hash() == other.model_hash()
    assert len({config_hash(plain), config_hash(tracked), config_hash(other)}) == 3
    # a cost without state terms keeps the key it had before state costs existed
    assert cost_key(plain.cost) == ["quadratic", None]
