"""Zero-order hold: the hand-worked double integrator, in Python and through the scenario file."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from stmpc.errors import ScenarioError
from stmpc.io.scenario_file import scenario_from_dict, scenario_units
from stmpc.problem.system import discretise

ROOT = Path(__file__).resolve().parents[2]


def test_double_integrator_by_hand():
    # x = (p, v), p' = v, v' = u: e^{A dt} = I + A dt (A² = 0), B = [dt²/2, dt]
    for dt in (0.1, 0.5, 2.0):
        A, B = discretise([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], dt)
        np.testing.assert_allclose(A, [[1.0, dt], [0.0, 1.0]], atol=1e-14)
        np.testing.assert_allclose(B, [[dt * dt / 2], [dt]], atol=1e-14)


def test_scalar_decay_by_hand():
    # x' = -a x + u: A = e^{-a dt}, B = (1 - e^{-a dt}) / a
    a, dt = 2.0, 0.3
    A, B = discretise([[-a]], [1.0], dt)
    assert A[0, 0] == pytest.approx(np.exp(-a * dt), abs=1e-14)
    assert B[0, 0] == pytest.approx((1 - np.exp(-a * dt)) / a, abs=1e-14)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "0.1"])
def test_bad_sampling_time_is_refused(bad):
    with pytest.raises(ValueError, match="dt"):
        discretise([[0.0]], [[1.0]], bad)


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="square"):
        discretise([[0.0, 1.0]], [[1.0]], 0.1)
    with pytest.raises(ValueError, match="rows"):
        discretise(np.zeros((2, 2)), [[1.0]], 0.1)


def _planar() -> dict:
    return tomllib.loads((ROOT / "scenarios" / "planar.toml").read_text())


def test_continuous_scenario_equals_the_discrete_one():
    discrete = _planar()
    continuous = copy.deepcopy(discrete)
    system = continuous["system"]
    system["A"] = [[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0]]
    system["B"] = [[0, 0], [0, 0], [1, 0], [0, 1]]
    system["continuous"] = True
    system["dt"] = 0.5  # planar.toml is the zero-order hold of this model over 0.5 s
    a, b = scenario_from_dict(discrete), scenario_from_dict(continuous)
    np.testing.assert_allclose(b.system.A, a.system.A, atol=1e-14)
    np.testing.assert_allclose(b.system.B, a.system.B, atol=1e-14)


@pytest.mark.parametrize("change, key, reason", [
    ({"continuous": True}, "system.dt", "required key is missing"),
    ({"continuous": True, "dt": 0}, "system.dt", "must be positive"),
    ({"continuous": True, "dt": "fast"}, "system.dt", "expected a number"),
    ({"dt": 0.5}, "system.dt", "given for a discrete-time model"),
    ({"continuous": "yes"}, "system.continuous", "expected true or false"),
    ({"continuous": True, "dt": 1e300}, "system.A", "overflows"),
])
def test_continuous_keys_are_validated(change, key, reason):
    data = _planar()
    data["system"].update(change)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.key == key and reason in info.value.reason


def test_units_as_a_table_or_a_list():
    data = _planar()
    data["system"]["units"] = {"px": "m", "vx": "m/s", "ax": "m/s^2"}
    assert scenario_units(scenario_from_dict(data)) == {"px": "m", "vx": "m/s", "ax": "m/s^2"}
    data["system"]["units"] = ["m", "m", "m/s", "m/s"]
    assert scenario_units(scenario_from_dict(data))["vy"] == "m/s"
    data["system"]["units"] = ["m", "m", "m/s", "m/s", "N", "N"]
    assert scenario_units(scenario_from_dict(data))["ay"] == "N"
    del data["system"]["units"]
    assert scenario_units(scenario_from_dict(data)) == {}


@pytest.mark.parametrize("units, key, reason", [
    ({"vxx": "m"}, "system.units.vxx", "did you mean 'vx'"),
    ({"px": 3}, "system.units.px", "expected a string"),
    (["m", "m"], "system.units", "expected a list of 4 units"),
    ("m", "system.units", "expected a table"),
])
def test_bad_units_are_refused(units, key, reason):
    data = _planar()
    data["system"]["units"] = units
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    assert info.value.key == key and reason in info.value.reason


def test_equals_scipy_zoh_on_random_coupled_systems():
    """Bit for bit what ``scipy.signal.cont2discrete(..., method="zoh")`` gives (the oracle),
    on random unstable and coupled systems up to 12 states."""
    from scipy.signal import cont2discrete

    rng = np.random.default_rng(3)
    for n, m in [(2, 1), (6, 3), (12, 6)]:
        A_c, B_c = rng.normal(size=(n, n)), rng.normal(size=(n, m))
        A, B = discretise(A_c, B_c, 0.3)
        A_ref, B_ref, *_ = cont2discrete((A_c, B_c, np.zeros((0, n)), np.zeros((0, m))), 0.3,
                                         method="zoh")
        np.testing.assert_array_equal(A, A_ref)
        np.testing.assert_array_equal(B, B_ref)
