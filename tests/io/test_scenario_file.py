"""Scenario files: the shipped scenarios load with the right numbers, and every malformed entry
is reported on its dotted key with what was expected."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from stmpc.errors import ScenarioError
from stmpc.io.scenario_file import load_scenario, scenario_from_dict, tomllib
from stmpc.problem.cost import L1InputCost, QuadraticInputCost
from stmpc.spec.parser import MAX_TIME

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
DRONE_TEXT = (SCENARIOS / "drone.toml").read_text()
DRONE_SPEC = ("F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & "
              "(z in [13,23]) U'[12,20] (z in [11,15])")
DELETE = object()


def drone_data() -> dict[str, Any]:
    return tomllib.loads(DRONE_TEXT)


def edited(changes: dict[str, Any]) -> dict[str, Any]:
    """The drone data with dotted keys replaced (``DELETE`` removes the key)."""
    data = copy.deepcopy(drone_data())
    for dotted, value in changes.items():
        *path, last = dotted.split(".")
        table = data
        for part in path:
            table = table.setdefault(part, {})
        if value is DELETE:
            del table[last]
        else:
            table[last] = value
    return data


def raises(changes: dict[str, Any]) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(edited(changes))
    return info.value


# --------------------------------------------------------------------------- shipped files
def test_drone_file_matches_the_case_study(drone):
    assert drone.name == "drone"
    assert drone.state_names == ("z", "vz")
    assert drone.system.input_names == ("u",)
    np.testing.assert_array_equal(drone.system.A, [[1.0, 0.5], [0.0, 1.0]])
    np.testing.assert_array_equal(drone.system.B, [[0.5], [1.0]])
    np.testing.assert_array_equal(drone.x0, [6.0, 0.0])
    assert drone.horizon == 20
    assert drone.task.end == 20
    # X = [0,100] x [-5,5]: corners in, points just outside out
    assert drone.X.contains(np.array([0.0, -5.0])) and drone.X.contains(np.array([100.0, 5.0]))
    assert not drone.X.contains(np.array([100.01, 0.0]))
    assert not drone.X.contains(np.array([50.0, -5.01]))
    assert drone.U.contains(np.array([2.5])) and not drone.U.contains(np.array([2.51]))
    assert drone.W.contains(np.array([0.05, -0.05])) and not drone.W.contains(np.array([0.06, 0]))
    assert isinstance(drone.cost, QuadraticInputCost) and drone.cost.R is None
    assert drone.controller.K == 0.15 and drone.controller.T_max == 5
    assert drone.controller.robust_first_step is True
    assert drone.simulation.disturbance == "uniform"
    assert drone.simulation.runs == 20 and drone.simulation.seed == 0
    assert drone.regions == {"A1": "z in [12, 14]", "A2": "z in [5, 15]",
                             "A3_1": "z in [13, 23]", "A3_2": "z in [11, 15]"}
    assert drone.source["task"]["spec"] == DRONE_SPEC


def test_drone_normal_form_has_the_three_subtasks_of_the_case_study(drone):
    subs = drone.normal_form.subtasks
    assert [(s.kind, s.a, s.b) for s in subs] == [("U", 0, 8), ("G", 0, 8), ("U", 12, 20)]
    # F[0,8] z in [12,14]: reach region holds at 13, not at 14.5
    reach = drone.normal_form.reach_region(0)
    assert reach.holds(np.array([13.0, 0.0])) and not reach.holds(np.array([14.5, 0.0]))


def test_planar_file_is_a_four_state_double_integrator(planar):
    dt = 0.5
    assert planar.system.n == 4 and planar.system.m == 2
    A = np.eye(4)
    A[0, 2] = A[1, 3] = dt
    B = np.array([[dt**2 / 2, 0], [0, dt**2 / 2], [dt, 0], [0, dt]])
    np.testing.assert_array_equal(planar.system.A, A)
    np.testing.assert_array_equal(planar.system.B, B)
    kinds = sorted(s.kind for s in planar.normal_form.subtasks)
    assert kinds == ["G", "U", "U"]
    assert planar.horizon >= planar.task.end
    assert planar.X.contains(planar.x0)


def test_load_scenario_keeps_the_raw_dict_as_source(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(DRONE_TEXT)
    scenario = load_scenario(path)
    assert scenario.source == drone_data()
    assert scenario.model_hash() == load_scenario(SCENARIOS / "drone.toml").model_hash()


# --------------------------------------------------------------------------- valid variants
def test_missing_controller_and_simulation_give_the_defaults():
    scenario = scenario_from_dict(edited({"controller": DELETE, "simulation": DELETE,
                                          "task.regions": DELETE, "task.cost": DELETE,
                                          "description": DELETE}))
    assert scenario.controller.K == 0.15 and scenario.controller.solver == "auto"
    assert scenario.simulation.runs == 20 and scenario.simulation.disturbance == "uniform"
    assert scenario.regions == {}
    assert isinstance(scenario.cost, QuadraticInputCost)


def test_polytope_sets_equal_the_same_box():
    box = scenario_from_dict(drone_data())
    poly = scenario_from_dict(edited({"sets.U": {"A": [[1.0], [-1.0]], "b": [2.5, 2.5]}}))
    points = np.linspace(-3, 3, 61).reshape(-1, 1)
    np.testing.assert_array_equal(poly.U.contains(points), box.U.contains(points))


def test_bounded_non_box_polytope_is_accepted():
    # triangle z >= 0, vz >= -5, z + vz <= 100 ... and vz <= 5
    triangle = {"A": [[-1.0, 0.0], [0.0, -1.0], [1.0, 1.0], [0.0, 1.0]],
                "b": [0.0, 5.0, 100.0, 5.0]}
    scenario = scenario_from_dict(edited({"sets.X": triangle}))
    assert scenario.X.n_constraints == 4


def test_integer_entries_are_accepted():
    scenario = scenario_from_dict(edited({"sets.W": {"lower": [-1, -1], "upper": [1, 1]},
                                          "system.x0": [6, 0]}))
    assert scenario.W.contains(np.zeros(2)) and scenario.x0.dtype == float


@pytest.mark.parametrize("W", [{"lower": [0, 0], "upper": [0, 0]},
                               {"lower": [-0.05, 0], "upper": [0.05, 0]},
                               {"A": [[1, 1], [-1, -1], [1, 0], [-1, 0]],
                                "b": [0, 0, 0.1, 0.1]}])
def test_zero_width_disturbance_set_is_rejected(W):
    """DESIGN.md §3.9: a lower-dimensional W is rejected with a clear message."""
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(edited({"sets.W": W}))
    assert info.value.key == "sets.W" and "has no interior" in str(info.value)


@pytest.mark.parametrize(
    ("cost", "kind", "weight"),
    [
        ("l1", L1InputCost, [1.0]),
        ({"type": "l1", "weights": [2.0]}, L1InputCost, [2.0]),
        ({"type": "l1"}, L1InputCost, [1.0]),
        ({"type": "quadratic", "R": [[3.0]]}, QuadraticInputCost, [[3.0]]),
        ({"type": "quadratic"}, QuadraticInputCost, [[1.0]]),
    ],
)
def test_cost_variants(cost, kind, weight):
    scenario = scenario_from_dict(edited({"task.cost": cost}))
    assert isinstance(scenario.cost, kind)
    np.testing.assert_array_equal(scenario.cost.weight(1), weight)


def test_controller_and_simulation_values_are_read():
    scenario = scenario_from_dict(edited({
        "controller": {"K": 0, "T_max": 10, "robust_first_step": False, "solver": "scip",
                       "time_limit": 5, "gap": 1e-6},
        "simulation": {"disturbance": "vertex", "runs": 3, "seed": 7},
    }))
    c, s = scenario.controller, scenario.simulation
    assert (c.K, c.T_max, c.robust_first_step, c.solver, c.time_limit, c.gap) == (
        0.0, 10, False, "scip", 5.0, 1e-6)
    assert (s.disturbance, s.runs, s.seed) == ("vertex", 3, 7)


# --------------------------------------------------------------------------- file errors
def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == str(path) and "no such scenario file" in info.value.reason


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert info.value.key == str(tmp_path) and "cannot read the file" in info.value.reason


def test_non_utf8_file(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert "not UTF-8 text (byte 11)" in info.value.reason


def test_toml_syntax_error_names_file_and_line(tmp_path):
    path = tmp_path / "broken.toml"
    lines = DRONE_TEXT.splitlines()
    index = next(i for i, line in enumerate(lines) if line.startswith("x0"))
    lines[index] = "x0 = = [6.0, 0.0]"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == str(path)
    assert info.value.reason.startswith(f"TOML syntax error at line {index + 1}, column 6: ")
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ('name = "drone"\nsystem = ', "TOML syntax error at the end of the file: Invalid value"),
        ('name = "drone"\nname = "again"\n', "TOML syntax error at line 2, column 15: "
         "Cannot overwrite a value"),
    ],
)
def test_toml_errors_at_the_end_of_the_file_and_on_duplicate_keys(tmp_path, text, reason):
    path = tmp_path / "end.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == str(path) and info.value.reason == reason


def test_toml_dates_are_reported_by_type(tmp_path):
    path = tmp_path / "date.toml"
    path.write_text(DRONE_TEXT.replace('name = "drone"', "name = 2024-01-01"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == "name" and info.value.reason == "expected a string, got date"


def test_root_must_be_a_table():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict([1, 2], source="here.toml")  # type: ignore[arg-type]
    assert info.value.key == "here.toml" and "expected a table of keys" in info.value.reason


# --------------------------------------------------------------------------- key errors
@pytest.mark.parametrize(
    ("changes", "key", "message"),
    [
        ({"name": DELETE}, "name", "required key is missing"),
        ({"system.x0": DELETE}, "system.x0", "required key is missing"),
        ({"sets.W": DELETE}, "sets.W", "required key is missing"),
        ({"task.spec": DELETE}, "task.spec", "required key is missing"),
        ({"sets.X.upper": DELETE}, "sets.X.upper", "required key is missing"),
        ({"sets.U": {"A": [[1.0], [-1.0]]}}, "sets.U.b", "required key is missing"),
        ({"sytem": {}}, "sytem", "unknown key; did you mean 'system'?"),
        ({"task.horizn": 3}, "task.horizn", "did you mean 'horizon'?"),
        ({"controller.T_Max": 3}, "controller.T_Max", "did you mean 'T_max'?"),
        ({"simulation.sed": 3}, "simulation.sed", "did you mean 'seed'?"),
        ({"system.C": [[1.0]]}, "system.C",
         "unknown key (allowed: states, inputs, A, B, x0, continuous, dt, units)"),
        ({"sets.X.A": [[1.0, 0.0]]}, "sets.X.lower", "use either A, b or lower/upper"),
        ({"sets.Y": {}}, "sets.Y", "unknown key (allowed: X, U, W)"),
        ({"task.cost": {"type": "quadratic", "r": [[1.0]]}}, "task.cost.r",
         "did you mean 'R'?"),
        ({"controller.t_max": 3}, "controller.t_max", "did you mean 'T_max'?"),
    ],
)
def test_missing_and_unknown_keys(changes, key, message):
    error = raises(changes)
    assert error.key == key
    assert message in error.reason


# --------------------------------------------------------------------------- value errors
@pytest.mark.parametrize(
    ("changes", "key", "message"),
    [
        ({"system.A": [[1.0, math.nan], [0.0, 1.0]]}, "system.A[0][1]",
         "must be a finite number, got nan"),
        ({"controller.K": math.inf}, "controller.K", "must be a finite number, got inf"),
        ({"sets.X.upper": [-math.inf, 5.0]}, "sets.X.upper[0]", "got -inf"),
        ({"name": 3}, "name", "expected a string, got an integer (3)"),
        ({"name": "  "}, "name", "must not be empty"),
        ({"name": {"first": "drone"}}, "name", "expected a string, got a table"),
        ({"description": ["x"]}, "description", "expected a string, got a list"),
        ({"system": "drone"}, "system", "expected a table, got a string ('drone')"),
        ({"sets": 1}, "sets", "expected a table, got an integer (1)"),
        ({"system.states": []}, "system.states",
         "expected a nonempty list of state names, got an empty list"),
        ({"system.states": "z"}, "system.states", "got a string ('z')"),
        ({"system.states": ["z", 1]}, "system.states[1]", "expected a name (string)"),
        ({"system.states": ["z", "2v"]}, "system.states[1]", "'2v' is not a valid name"),
        ({"system.states": ["z", "v-z"]}, "system.states[1]", "'v-z' is not a valid name"),
        ({"system.states": ["z", "F"]}, "system.states[1]",
         "'F' is a keyword of the task language"),
        ({"system.states": ["in", "vz"]}, "system.states[0]", "keyword of the task language"),
        ({"system.states": ["z", "z"]}, "system.states[1]", "duplicate state name 'z'"),
        ({"system.inputs": ["u", "u"]}, "system.inputs[1]", "duplicate input name 'u'"),
        ({"system.inputs": ["z"]}, "system.inputs", "name 'z' is also a state name"),
        ({"system.A": [[1.0, 0.5]]}, "system.A",
         "expected a 2x2 matrix as a list of 2 rows (rows and columns per state z, vz), "
         "got 1 rows"),
        ({"system.A": [[1.0, 0.5], [0.0]]}, "system.A[1]", "expected 2 columns"),
        ({"system.A": [[1.0, 0.5], [0.0, "1"]]}, "system.A[1][1]",
         "expected a number, got a string ('1')"),
        ({"system.A": [[1.0, 0.5], [0.0, True]]}, "system.A[1][1]",
         "expected a number, got a boolean (True)"),
        ({"system.A": [1.0, 0.5]}, "system.A", "got a list whose first entry is a number (1.0)"),
        ({"system.B": [[0.5, 1.0]]}, "system.B",
         "expected a 2x1 matrix as a list of 2 rows (rows per state z, vz, columns per input u)"),
        ({"system.B": [[0.5, 0.0], [1.0, 0.0]]}, "system.B[0]", "expected 1 columns"),
        ({"system.x0": [6.0]}, "system.x0",
         "expected a list of 2 numbers (one per state z, vz), got 1 numbers"),
        ({"system.x0": 6.0}, "system.x0", "got a number (6.0)"),
        ({"system.x0": [6.0, "0"]}, "system.x0[1]", "expected a number"),
        ({"system.x0": [-1.0, 0.0]}, "system.x0", "[-1, 0] is outside sets.X"),
        ({"system.x0": [6.0, 5.5]}, "system.x0", "violates constraint 1: 1*vz <= 5"),
    ],
)
def test_value_errors(changes, key, message):
    error = raises(changes)
    assert error.key == key
    assert message in error.reason
    assert str(error) == f"{key}: {error.reason}"


@pytest.mark.parametrize(
    ("changes", "key", "message"),
    [
        ({"sets.X": [0, 1]}, "sets.X", "expected a table, got a list"),
        ({"sets.X.lower": [0.0, -5.0, 1.0]}, "sets.X.lower",
         "expected a list of 2 numbers (one per state z, vz), got 3 numbers"),
        ({"sets.U.upper": [2.5, 2.5]}, "sets.U.upper",
         "expected a list of 1 numbers (one per input u), got 2 numbers"),
        ({"sets.W.lower": [-0.05]}, "sets.W.lower", "one per state z, vz"),
        ({"sets.X.lower": [0.0, 6.0]}, "sets.X",
         "lower > upper for state 'vz' (6 > 5): the set is empty"),
        ({"sets.U": {"A": [[1.0], [-1.0]], "b": [1.0]}}, "sets.U.A",
         "expected a 1x1 matrix"),
        ({"sets.U": {"A": [[1.0, 0.0], [-1.0, 0.0]], "b": [1.0, 1.0]}}, "sets.U.A[0]",
         "expected 1 columns (one row per entry of sets.U.b, one column per input u)"),
        ({"sets.X": {"A": [[1.0, 0.0]], "b": 1.0}}, "sets.X.b",
         "expected a list of numbers (one per constraint)"),
        ({"sets.X": {"A": [], "b": []}}, "sets.X", "has no constraint: the set is unbounded"),
        ({"sets.X": {"A": [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
                     "b": [-1.0, -1.0, 1.0, 1.0]}}, "sets.X",
         "the constraints A x <= b have no solution: the set is empty"),
        ({"sets.X": {"A": [[1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], "b": [100.0, 5.0, 5.0]}},
         "sets.X", "the set is unbounded (coordinate 0 is not bounded below)"),
        ({"sets.W": {"A": [[-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]], "b": [0.1, 0.1, 0.1]}},
         "sets.W", "the set is unbounded (coordinate 0 is not bounded above)"),
        ({"sets.X": {"A": [[1.0, 0.0], [-1.0, 0.0], [-1.0, 1.0]], "b": [100.0, 0.0, 1.0]}},
         "sets.X", "coordinate 1 is not bounded below"),
    ],
)
def test_set_errors(changes, key, message):
    error = raises(changes)
    assert error.key == key
    assert message in error.reason


@pytest.mark.parametrize(
    ("changes", "key", "message"),
    [
        ({"task": 20}, "task", "expected a table, got an integer (20)"),
        ({"task.horizon": 20.0}, "task.horizon", "expected an integer, got a number (20.0)"),
        ({"task.horizon": True}, "task.horizon", "expected an integer, got a boolean"),
        ({"task.horizon": 0}, "task.horizon", "must be >= 1, got 0"),
        ({"task.horizon": 15}, "task.horizon",
         "15 is shorter than the task, which looks at instant 20"),
        ({"task.spec": ""}, "task.spec", "must not be empty"),
        ({"task.spec": 3}, "task.spec", "expected a string"),
        ({"task.cost": "quadratc"}, "task.cost",
         "unknown cost type 'quadratc'; did you mean 'quadratic'? "
         "(expected one of quadratic, l1)"),
        ({"task.cost": "huber"}, "task.cost", "unknown cost type 'huber' (expected one of"),
        ({"task.cost": 2.0}, "task.cost", "expected \"quadratic\", \"l1\" or a table"),
        ({"task.cost": {"R": [[1.0]]}}, "task.cost.type", "missing (expected"),
        ({"task.cost": {"type": "l2"}}, "task.cost.type", "unknown cost type 'l2'"),
        ({"task.cost": {"type": "quadratic", "R": [[1.0, 0.0]]}}, "task.cost.R[0]",
         "expected 1 columns"),
        ({"task.cost": {"type": "quadratic", "R": [[0.0]]}}, "task.cost.R",
         "must be positive definite (smallest eigenvalue 0)"),
        ({"task.cost": {"type": "l1", "weights": [1.0, 2.0]}}, "task.cost.weights",
         "expected a list of 1 numbers (one per input u)"),
        ({"task.cost": {"type": "l1", "weights": [-1.0]}}, "task.cost.weights",
         "must be nonnegative, got [-1]"),
        ({"task.regions": ["A1"]}, "task.regions", "expected a table"),
        ({"task.regions": {"A1": 3}}, "task.regions.A1", "expected a string"),
        ({"task.regions": {"A1": "w in [1, 2]"}}, "task.regions.A1",
         "not a state formula over z, vz"),
        ({"controller": []}, "controller", "expected a table"),
        ({"controller.K": -0.1}, "controller.K", "must be >= 0, got -0.1"),
        ({"controller.K": "0.1"}, "controller.K", "expected a number, got a string ('0.1')"),
        ({"controller.K": False}, "controller.K", "expected a number, got a boolean"),
        ({"controller.T_max": 0}, "controller.T_max", "must be >= 1, got 0"),
        ({"controller.T_max": 2.5}, "controller.T_max", "expected an integer, got a number"),
        ({"controller.robust_first_step": 1}, "controller.robust_first_step",
         "expected true or false, got an integer (1)"),
        ({"controller.solver": "gurobi"}, "controller.solver",
         "unknown solver 'gurobi' (expected one of auto, bnb, scip)"),
        ({"controller.solver": "sicp"}, "controller.solver", "did you mean 'scip'?"),
        ({"controller.solver": 1}, "controller.solver", "expected a string (auto, bnb, scip)"),
        ({"controller.time_limit": 0}, "controller.time_limit", "must be positive, got 0"),
        ({"controller.gap": -1e-3}, "controller.gap", "must be >= 0"),
        ({"simulation": "x"}, "simulation", "expected a table"),
        ({"simulation.disturbance": "vertx"}, "simulation.disturbance",
         "unknown disturbance model 'vertx'; did you mean 'vertex'?"),
        ({"simulation.disturbance": "gaussian"}, "simulation.disturbance",
         "(expected one of uniform, vertex, zero, adversarial)"),
        ({"simulation.runs": 0}, "simulation.runs", "must be >= 1, got 0"),
        ({"simulation.seed": -1}, "simulation.seed", "must be >= 0, got -1"),
        ({"simulation.seed": 1.0}, "simulation.seed", "expected an integer"),
    ],
)
def test_task_and_settings_errors(changes, key, message):
    error = raises(changes)
    assert error.key == key
    assert message in error.reason


def test_non_symmetric_weight_matrix():
    data = edited({"system.inputs": ["u1", "u2"], "system.B": [[0.5, 0.0], [1.0, 1.0]],
                   "sets.U": {"lower": [-1.0, -1.0], "upper": [1.0, 1.0]},
                   "task.cost": {"type": "quadratic", "R": [[1.0, 0.5], [0.0, 1.0]]}})
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.key == "task.cost.R" and info.value.reason == "must be symmetric"


def test_task_parse_error_keeps_the_parser_position():
    spec = "F[0,8] (z in [12,14]) & G[0,8] (h in [5,15])"
    error = raises({"task.spec": spec})
    assert error.key == "task.spec"
    position = spec.index("h")
    assert f"position {position}" in error.reason
    assert spec in error.reason  # the text and the caret line are kept


def test_nested_temporal_operator_is_a_task_spec_error():
    error = raises({"task.spec": "F[0,8] (G[0,2] (z in [12,14]))"})
    assert error.key == "task.spec"
    assert "position" in error.reason


# --------------------------------------------------------------------------- regressions (fuzzing)
HUGE = 10**400


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"controller.K": HUGE}, "controller.K"),
        ({"controller.gap": HUGE}, "controller.gap"),
        ({"system.A": [[HUGE, 0.5], [0.0, 1.0]]}, "system.A[0][0]"),
        ({"system.x0": [6.0, -HUGE]}, "system.x0[1]"),
        ({"sets.X.upper": [HUGE, 5.0]}, "sets.X.upper[0]"),
        ({"task.cost": {"type": "l1", "weights": [HUGE]}}, "task.cost.weights[0]"),
    ],
    ids=["K", "gap", "A", "x0", "X", "weights"],
)
def test_integer_too_large_for_a_float_is_a_scenario_error_not_an_overflow_error(changes, key):
    error = raises(changes)
    assert error.key == key
    assert error.reason.startswith("must be a finite number, got ")
    assert error.reason.endswith("integer of about 400 digits, too large for a float")


@pytest.mark.parametrize(
    ("changes", "key", "reason"),
    [
        ({"name": 10**5000}, "name", "expected a string, got an integer of about 5000 digits"),
        ({"simulation.runs": -(10**5000)}, "simulation.runs",
         "must be >= 1, got a negative integer of about 5000 digits"),
        ({"controller.solver": "x" * 10_000}, "controller.solver",
         "unknown solver 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx... (10002 characters) "
         "(expected one of auto, bnb, scip)"),
    ],
    ids=["name", "runs", "long-string"],
)
def test_values_too_long_to_print_are_described_not_converted(changes, key, reason):
    """An integer of more than 4300 digits cannot even be turned into text (ValueError)."""
    error = raises(changes)
    assert (error.key, error.reason) == (key, reason)


@pytest.mark.parametrize(
    ("changes", "key", "reason"),
    [
        ({"task.horizon": HUGE}, "task.horizon",
         f"must be <= {MAX_TIME}, got an integer of about 400 digits"),
        ({"task.horizon": MAX_TIME + 1}, "task.horizon", f"must be <= {MAX_TIME}, got 1000001"),
        ({"controller.T_max": 10**9}, "controller.T_max", f"must be <= {MAX_TIME}, got 1000000000"),
        ({"simulation.runs": 2**63}, "simulation.runs",
         f"must be <= {2**63 - 1}, got 9223372036854775808"),
        ({"simulation.seed": HUGE}, "simulation.seed",
         f"must be <= {2**63 - 1}, got an integer of about 400 digits"),
        ({"controller.time_limit": 1e300}, "controller.time_limit",
         "must be <= 1e+20 s (SCIP's largest), got 1e+300"),
        ({"task.spec": "F[0,1000000000] z >= 1"}, "task.spec",
         f"time bound 1000000000 is too large (at most {MAX_TIME}) (at position 4)"),
    ],
    ids=["horizon-huge", "horizon", "T_max", "runs", "seed", "time_limit", "window"],
)
def test_enormous_counts_and_windows_are_rejected(changes, key, reason):
    error = raises(changes)
    assert error.key == key
    assert error.reason.startswith(reason)


def test_deeply_nested_list_is_a_scenario_error_not_a_recursion_error():
    deep: list = [1.0]
    for _ in range(10_000):
        deep = [deep]
    error = raises({"system.x0": deep})
    assert error.key == "system.x0[0]" and error.reason == "expected a number, got a list"
    error = raises({"system.A": [[1.0, 0.5], deep]})
    assert error.key == "system.A[1][0]"


@pytest.mark.parametrize(
    ("tail", "reason"),
    [
        ("deep = " + "[" * 5000 + "]" * 5000,
         "TOML syntax error: arrays or tables nested too deeply"),
        ("deep = " + "{a = " * 3000 + "1" + "}" * 3000,
         "TOML syntax error: arrays or tables nested too deeply"),
        ("long = 1" + "0" * 5000,
         "TOML syntax error: Exceeds the limit (4300 digits) for integer string conversion"),
    ],
    ids=["arrays", "tables", "long-integer"],
)
def test_toml_that_tomllib_cannot_follow_is_a_syntax_error_not_a_recursion_or_value_error(
        tmp_path, tail, reason):
    path = tmp_path / "deep.toml"
    path.write_text(tail + "\n" + DRONE_TEXT)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == str(path)
    assert info.value.reason.startswith(reason)


def test_polytope_rows_of_extreme_magnitude_are_scaled_before_the_lp():
    """{1e308 z <= 5e306, -1e308 z <= 5e306, |vz| <= 0.05} is |z| <= 0.05: it was read as empty."""
    W = {"A": [[1e308, 0.0], [-1e308, 0.0], [0.0, 1.0], [0.0, -1.0]],
         "b": [5e306, 5e306, 0.05, 0.05]}
    scenario = scenario_from_dict(edited({"sets.W": W}))
    assert scenario.W.contains(np.array([0.049, -0.05]))
    assert not scenario.W.contains(np.array([0.051, 0.0]))
    zero_row = {"A": [[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
                "b": [-1.0, 1.0, 1.0, 1.0, 1.0]}
    error = raises({"sets.W": zero_row})
    assert error.key == "sets.W" and "a zero row of A has a negative entry of b" in error.reason


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("F[0,5] (z >= 3 & z <= 1)",
         "in F[0, 5] (z >= 3 & z <= 1): the region to reach 'z >= 3 & z <= 1' has no point in "
         "sets.X, so the task can never be satisfied"),
        ("G[0,5] (z >= 3 & z <= 1)",
         "in G[0, 5] (z >= 3 & z <= 1): the region 'z >= 3 & z <= 1' has no point in sets.X"),
        ("(z >= 0) U'[0,5] (z >= 3 & z <= 1)", "the region to reach 'z >= 3 & z <= 1' has no"),
        ("(z <= 0) U'[2,5] (z >= 3)", "the regions 'z <= 0' and 'z >= 3' have no common point "
         "in sets.X (both must hold at the instant the second is reached)"),
        ("(z <= 0) U[2,5] (z >= 3)", "in (z <= 0) U[2, 5] (z >= 3): the regions 'z <= 0' and"),
        ("F[0,5] z >= 200", "the region to reach 'z >= 200' has no point in sets.X"),
        ("G[0,5] (z >= 200 | z <= -1)", "the region 'z >= 200 | z <= -1' has no point"),
        ("F[0,5] false", "the region to reach '!true' has no point in sets.X"),
        ("F[0,5] (0*z >= 1)", "the region to reach '0 >= 1' has no point in sets.X"),
        ("F[0,5] (-9*vz in [1e300, 1e300])", "the region to reach '-9*vz in [1e+300, 1e+300]'"),
        ("F[0,8] (z in [12,14]) & G[0,8] (z in [5,15]) & (z in [13,23]) U'[12,20] (vz >= 6)",
         "in (z in [13, 23]) U'[12, 20] (vz >= 6): the region to reach 'vz >= 6' has no point"),
    ],
    ids=["F", "G", "U'-reach", "U'-both", "U-both", "F-outside-X", "G-union-outside-X", "false",
         "zero-row", "beyond-highs-infinity", "third-part"],
)
def test_task_whose_region_has_no_point_in_X_is_rejected_on_task_spec(spec, message):
    error = raises({"task.spec": spec})
    assert error.key == "task.spec"
    assert message in error.reason


@pytest.mark.parametrize(
    "spec",
    ["F[0,5] (z in [3, 3])", "G[0,5] (z >= 200 | z <= 0)", "F[0,5] (z >= 100)",
     "(z <= 3) U'[2,5] (z >= 3)", "G[0,20] (vz >= -5 & vz <= 5)"],
    ids=["point", "union-touching-X", "boundary", "both-on-a-face", "all-of-X"],
)
def test_regions_that_only_touch_X_are_accepted(spec):
    assert scenario_from_dict(edited({"task.spec": spec})).task.text == spec


def test_too_many_disjuncts_is_a_scenario_error_not_a_spec_error():
    body = " & ".join(["(z >= 1 | vz >= 1)"] * 13)  # 2**13 disjuncts
    for spec in (f"G[0,5] ({body})", f"F[0,5] ({body})"):
        error = raises({"task.spec": spec})
        assert error.key == "task.spec" and "expands to 8192 disjuncts" in error.reason
