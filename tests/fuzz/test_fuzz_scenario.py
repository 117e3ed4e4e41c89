"""Fuzzing the scenario loader: mutated scenario dicts and TOML files in, a Scenario or a
ScenarioError naming the dotted key out.

Starting from the shipped scenarios (``scenarios/drone.toml``, ``scenarios/planar.toml``), values
are replaced by junk of every type (NaN, ±inf, 10**400, strings, tables, booleans, dates, deep
lists), keys deleted and added, arrays reshaped, sets made empty or unbounded, tasks given
empty regions or enormous windows, and TOML text broken. Whatever comes in,
:func:`~stmpc.io.scenario_file.scenario_from_dict` and
:func:`~stmpc.io.scenario_file.load_scenario` return a :class:`Scenario` that passes an
independent check, or raise :class:`~stmpc.errors.ScenarioError` whose message starts with the
key; nothing else escapes (no ValueError, OverflowError, RecursionError, numpy or SciPy
error).
"""

from __future__ import annotations

import copy
import re
import tempfile
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fuzz_strategies import FUZZ, FUZZ_EXAMPLES, mutated_data, mutated_toml
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import linprog

from stmpc.errors import ScenarioError
from stmpc.io.scenario_file import load_scenario, scenario_from_dict, tomllib
from stmpc.problem.scenario import Scenario
from stmpc.spec.normal_form import normalize
from stmpc.spec.parser import parse_task
from stmpc.spec.regions import region_of

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
TEXTS = {name: (SCENARIOS / f"{name}.toml").read_text() for name in ("drone", "planar")}
DATA = {name: tomllib.loads(text) for name, text in TEXTS.items()}
TOP_KEYS = {"name", "description", "system", "sets", "task", "controller", "simulation"}
KEY = re.compile(r"[^.\[]*")


def _share(count_in_2000: int) -> int:
    """A least count measured on 2,000 examples, scaled to :data:`FUZZ_EXAMPLES` (at least 1)."""
    return max(1, count_in_2000 * FUZZ_EXAMPLES // 2000)


def has_a_point(A: np.ndarray, b: np.ndarray) -> bool:
    """``{x : A x <= b}`` is nonempty (SciPy's HiGHS LP, with rows scaled to unit norm)."""
    scale = np.abs(A).max(axis=1) if A.size else np.zeros(len(b))
    keep = scale > 0
    if np.any(b[~keep] < 0):
        return False
    with np.errstate(over="ignore"):  # a bound of 1e300 over a row of 5e-324 is +inf
        A, b = A[keep] / scale[keep, None], b[keep] / scale[keep]
        norms = np.linalg.norm(A, axis=1)
        A, b = A / norms[:, None], b / norms
    res = linprog(np.zeros(A.shape[1]), A_ub=A, b_ub=b + 1e-9, bounds=[(None, None)] * A.shape[1],
                  method="highs")
    return res.status == 0


def region_meets_X(formula, scenario: Scenario) -> bool:
    """Some DNF member of ``formula`` has a point in ``X`` (independent of the loader's check)."""
    X = scenario.X
    for member in region_of(formula, scenario.system.n).disjuncts:
        A = np.vstack([X.A, -member.coeffs])
        b = np.concatenate([X.b, -member.bounds])
        if has_a_point(A, b):
            return True
    return False


def check_scenario(scenario: Scenario, deep: bool = True) -> None:
    """What a loaded scenario guarantees, checked without the loader's own code (``deep``: also
    the linear programs, that U and W and every region the task needs have a point)."""
    n, m = scenario.system.n, scenario.system.m
    assert scenario.system.A.shape == (n, n) and scenario.system.B.shape == (n, m)
    for array in (scenario.system.A, scenario.system.B, scenario.x0, scenario.X.A, scenario.X.b,
                  scenario.U.A, scenario.U.b, scenario.W.A, scenario.W.b):
        assert np.all(np.isfinite(array))
    assert scenario.X.dim == n and scenario.W.dim == n and scenario.U.dim == m
    assert np.all(scenario.X.A @ scenario.x0 <= scenario.X.b + 1e-9 * (1 + abs(scenario.X.b)))
    assert 1 <= scenario.task.end <= scenario.horizon
    c = scenario.controller
    assert c.K >= 0 and c.T_max >= 1 and c.time_limit > 0 and c.gap >= 0
    assert scenario.simulation.runs >= 1 and scenario.simulation.seed >= 0
    scenario.model_hash()
    if not deep:
        return
    for P in (scenario.U, scenario.W):  # X holds x0
        assert has_a_point(P.A, P.b)
    form = scenario.normal_form
    for i, sub in enumerate(form.subtasks):
        formula = sub.keep if sub.kind == "G" else form.witness_formula(i)
        assert region_meets_X(formula, scenario), (i, sub)


def check_error(err: ScenarioError, data: Callable[[], object], source: str) -> None:
    """The message starts with the key; the key is the source, or a dotted key whose first part
    is a key of the format or of the document ``data()`` (an unknown key is named as written)."""
    assert str(err).startswith(f"{err.key}: ") and err.reason
    if err.key == source:
        return
    if KEY.match(err.key).group() not in TOP_KEYS:  # an unknown key, maybe with a dot in it
        document = data()
        assert isinstance(document, dict), err.key
        assert any(err.key == key or err.key.startswith((f"{key}.", f"{key}["))
                   for key in map(str, document)), err.key


def check_really_unsatisfiable(data: dict) -> None:
    """Some sub-task of the rejected task has a region without a point in X (by the oracle)."""
    trivial = copy.deepcopy(data)
    trivial["task"]["spec"] = "G[0,0] true"
    try:
        scenario = scenario_from_dict(trivial)
    except ScenarioError:
        return  # something after task.spec is broken too; nothing to compare with
    task = parse_task(data["task"]["spec"], scenario.state_names)
    form = normalize(task, scenario.system.n, scenario.horizon)
    needed = [sub.keep if sub.kind == "G" else form.witness_formula(i)
              for i, sub in enumerate(form.subtasks)]
    assert not all(region_meets_X(formula, scenario) for formula in needed)


# --------------------------------------------------------------------------- (d) dicts
def test_mutated_scenario_dicts_give_a_checked_scenario_or_a_keyed_error():
    outcomes: Counter[str] = Counter()

    @FUZZ
    @given(data=st.sampled_from(sorted(DATA)).flatmap(lambda name: mutated_data(DATA[name])))
    def run(data):
        try:
            scenario = scenario_from_dict(data, source="fuzz.toml")
        except ScenarioError as err:
            check_error(err, lambda: data, "fuzz.toml")
            if err.key == "task.spec" and "can never be satisfied" in err.reason:
                check_really_unsatisfiable(data)
                outcomes["<unsatisfiable>"] += 1
            outcomes[err.key] += 1
            return
        check_scenario(scenario)
        outcomes["<loaded>"] += 1

    run()
    # every example counted
    assert sum(outcomes.values()) - outcomes["<unsatisfiable>"] >= FUZZ_EXAMPLES
    # the mutations reach both outcomes and many different keys
    # the rejection path is exercised in the full run (rare: none in 300 examples)
    unsatisfiable = 10 if FUZZ_EXAMPLES >= 2000 else 0
    assert outcomes["<loaded>"] >= _share(50) and \
        outcomes["<unsatisfiable>"] >= unsatisfiable, outcomes
    assert len(outcomes) >= 40, outcomes
    for key in ("task.spec", "sets.X", "sets.U", "sets.W", "system.x0", "system.A"):
        assert any(k == key or k.startswith(key + ".") or k.startswith(key + "[")
                   for k in outcomes), (key, outcomes)


# --------------------------------------------------------------------------- (e) TOML text
def parsed(text: str) -> dict | None:
    """The TOML document, or ``None`` when it does not parse."""
    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError, ValueError):
        return None


@pytest.fixture(scope="module")
def folder():
    with tempfile.TemporaryDirectory() as name:
        yield Path(name)


def test_mutated_toml_files_give_a_checked_scenario_or_a_keyed_error(folder):
    outcomes: Counter[str] = Counter()
    path = folder / "fuzz.toml"

    @FUZZ
    @given(text=st.sampled_from(sorted(TEXTS)).flatmap(lambda name: mutated_toml(TEXTS[name])))
    def run(text):
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        try:
            scenario = load_scenario(path)
        except ScenarioError as err:
            check_error(err, lambda: parsed(text), str(path))
            if err.key == str(path):
                assert err.reason.startswith(("TOML syntax error", "not UTF-8 text")), err.reason
                outcomes["<file>"] += 1
            else:
                outcomes[err.key] += 1
            return
        check_scenario(scenario, deep=False)  # the dict test does the LPs
        outcomes["<loaded>"] += 1

    run()
    assert sum(outcomes.values()) >= FUZZ_EXAMPLES  # every example counted
    assert outcomes["<loaded>"] >= _share(50) and outcomes["<file>"] >= _share(200), outcomes
    assert len(outcomes) >= 15, outcomes
