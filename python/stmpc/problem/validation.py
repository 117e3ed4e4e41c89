"""Validation of a problem description: the contents of a scenario file (a dict) in, a
validated :class:`~stmpc.problem.scenario.Scenario` out. Reading the TOML file is
:func:`stmpc.io.scenario_file.load_scenario`; :func:`stmpc.problem.Problem` builds the same dict
from Python objects.

The format (every table and key below; ``#`` marks optional entries)::

    name = "drone"
    description = "..."                  # optional
    [system]
    states = ["z", "vz"]                 # identifiers, not words of the task language
    inputs = ["u"]
    A = [[1.0, 0.5], [0.0, 1.0]]         # n x n
    B = [[0.5], [1.0]]                   # n x m
    x0 = [6.0, 0.0]                      # n, inside X
    continuous = false                   # optional; true: A, B are those of x' = A x + B u,
                                         #   discretised by a zero-order hold over dt
    # dt = 0.5                           # sampling time, required with continuous = true only
    units = { z = "m", vz = "m/s" }      # optional, for plots: a table over state and input
                                         #   names, or a list (per state [, per input])
    [sets.X]                             # a box ...
    lower = [0.0, -5.0]
    upper = [100.0, 5.0]
    [sets.U]                             # ... or a polytope {u : A u <= b}
    A = [[1.0], [-1.0]]
    b = [2.5, 2.5]
    [sets.W]
    lower = [-0.05, -0.05]
    upper = [0.05, 0.05]
    [task]
    horizon = 20                         # T >= the last instant the task looks at
    spec = "F[0,8] (z in [12,14]) & ..."
    cost = "quadratic"                   # optional: "quadratic" | "l1" |
                                         # {type = "quadratic", R = [[1.0]]} |
                                         # {type = "l1", weights = [1.0]}
    # [task.cost]                        # or a table; quadratic with state terms:
    # type = "quadratic"                 #   J = Σ u'Ru + Σ_{k>=1} (x_k-r_k)'Q(x_k-r_k)
    # R = [[1.0]]                        #       + (x_T-r_T)'P(x_T-r_T)
    # Q = [0.1, 0.0]                     # n x n PSD; a number s (s·I) or the diagonal
    # terminal = 1.0                     # P, the weight on x_T; same forms as Q
    # reference = [13.0, 0.0]            # r: n numbers, or T+1 rows (instants 0..T)
    [task.regions]                       # optional: names of state formulae, for plots
    A1 = "z in [12, 14]"
    [controller]                         # optional, defaults of ControllerSettings
    K = 0.15                             # >= 0
    T_max = 5                            # >= 1
    robust_first_step = true
    solver = "auto"                      # auto | bnb | scip
    time_limit = 60.0                    # seconds, > 0
    gap = 1e-9                           # relative, >= 0
    interval_aware = false               # plan for the interval (DESIGN.md §3.10)
    interval_budget = 0.3                # relative extra cost allowed, >= 0
    interval_budget_basis = "run"        # run (spent + J*) | plan (J* at the trigger)
    [simulation]                         # optional, defaults of SimulationSettings
    disturbance = "uniform"              # uniform | vertex | zero | adversarial (DESIGN.md §4)
    runs = 20                            # >= 1
    seed = 0                             # >= 0

``X`` and ``W`` are sets of states (``n`` coordinates), ``U`` a set of inputs (``m``). Every
set must be nonempty and bounded (checked by linear programs, HiGHS through SciPy, on the rows
scaled to unit norm). Every region the task needs must have a point in ``X``: the region of a
``G``, the region to reach of an ``F``/``U``/``U'``, and for ``U``/``U'`` the two regions
together (at the witness instant both hold, DESIGN.md §1); otherwise the task can never be
satisfied and the scenario is rejected on ``task.spec``, naming the region (one LP per
polyhedron of the region's DNF, :func:`stmpc.geometry.ops.is_empty`). Regions that are each
nonempty but exclude one another over a shared window are not detected. A degenerate ``W`` is
rejected (DESIGN.md §3.9): it must contain a ball of diameter
:data:`~stmpc.tolerances.MIN_WIDTH` (a zero-width ``W`` makes every belief piece flat). Flat
regions (``z in [3,3]``, or a region touching ``X`` only on a face) are accepted and handled
soundly: the feasible sets drop members without interior, so no state is ever called safe
inside such a region (the controller then reports ``robust_step_unavailable``).

Numbers are finite everywhere (NaN and ±inf are rejected, as are integers too large for a
float); ``task.horizon`` and ``controller.T_max`` are at most
:data:`~stmpc.spec.parser.MAX_TIME`, ``simulation.runs`` and ``simulation.seed`` at most
``2**63 − 1``, ``controller.time_limit`` at most ``1e20`` s (SCIP's largest). Nesting deeper
than Python's parser of TOML can follow is reported as a syntax error of the file.

Every problem raises :class:`~stmpc.errors.ScenarioError` whose ``key`` is the dotted key of
the offending entry (``sets.X.lower``, ``system.A[1][0]``) and whose reason says what was
expected; an unknown key comes with the closest allowed name. A TOML syntax error names the
file and the line; a task the parser rejects is reported on ``task.spec`` with the parser's
message and position.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from stmpc.errors import ScenarioError, SolverError, SpecError
from stmpc.geometry.polytope import HPolytope
from stmpc.problem.cost import Cost, L1InputCost, QuadraticInputCost
from stmpc.problem.enums import DISTURBANCE_MODELS, SOLVERS
from stmpc.problem.scenario import BUDGET_BASES, ControllerSettings, Scenario, SimulationSettings
from stmpc.problem.system import LinearSystem
from stmpc.spec.ast import StateFormula, Task
from stmpc.spec.builder import NON_FINITE_WORDS, RESERVED_WORDS
from stmpc.spec.parser import MAX_TIME
from stmpc.spec.printing import format_state_formula, format_temporal
from stmpc.spec.regions import region_of
from stmpc.tolerances import MIN_WIDTH

#: Words of the task language that cannot name a state (or an input).
TASK_KEYWORDS = RESERVED_WORDS | NON_FINITE_WORDS

COST_TYPES = ("quadratic", "l1")
#: Largest ``simulation.runs`` and ``simulation.seed`` (a signed 64-bit integer).
MAX_INT = 2**63 - 1
#: Largest ``controller.time_limit`` in seconds (the largest SCIP accepts).
MAX_TIME_LIMIT = 1e20

_TOP_KEYS = {"name": True, "description": False, "system": True, "sets": True, "task": True,
             "controller": False, "simulation": False}
_SYSTEM_KEYS = {"states": True, "inputs": True, "A": True, "B": True, "x0": True,
                "continuous": False, "dt": False, "units": False}
_SETS_KEYS = {"X": True, "U": True, "W": True}
_TASK_KEYS = {"horizon": True, "spec": True, "cost": False, "regions": False}
_CONTROLLER_KEYS = {"K": False, "T_max": False, "robust_first_step": False, "solver": False,
                    "time_limit": False, "gap": False, "interval_aware": False,
                    "interval_budget": False, "interval_budget_basis": False}
_SIMULATION_KEYS = {"disturbance": False, "runs": False, "seed": False}


# --------------------------------------------------------------------------- entry points
def scenario_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate the parsed contents of a scenario file and build the :class:`Scenario`.

    ``data`` has the layout of the TOML format (module docstring); ``source`` names where it
    came from (the key of an error about the whole document, e.g. the file name). The raw
    mapping is kept in :attr:`Scenario.source`. Raises :class:`ScenarioError` naming the dotted key.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(source, f"expected a table of keys, got {_type_name(data)}")
    _check_finite(data, "")
    _check_keys(data, "", _TOP_KEYS)
    name = _string(data["name"], "name", nonempty=True)
    if "description" in data:
        _string(data["description"], "description")

    system_data = _table(data["system"], "system")
    _check_keys(system_data, "system", _SYSTEM_KEYS)
    states = _names(system_data["states"], "system.states", what="state")
    inputs = _names(system_data["inputs"], "system.inputs", what="input")
    clash = sorted(set(states) & set(inputs))
    if clash:
        raise ScenarioError("system.inputs", f"name {clash[0]!r} is also a state name")
    n, m = len(states), len(inputs)
    A = _matrix(system_data["A"], "system.A", (n, n), f"rows and columns per state {_list(states)}")
    B = _matrix(system_data["B"], "system.B", (n, m),
                f"rows per state {_list(states)}, columns per input {_list(inputs)}")
    x0 = _vector(system_data["x0"], "system.x0", n, f"one per state {_list(states)}")
    A, B = _discretised(system_data, A, B)
    _units(system_data.get("units", {}), "system.units", states, inputs)
    system = LinearSystem(A, B, tuple(states), tuple(inputs))

    sets_data = _table(data["sets"], "sets")
    _check_keys(sets_data, "sets", _SETS_KEYS)
    X = _polytope(sets_data["X"], "sets.X", states, "state")
    U = _polytope(sets_data["U"], "sets.U", inputs, "input")
    W = _polytope(sets_data["W"], "sets.W", states, "state")
    _check_full_dimensional(W, "sets.W", states)
    if not X.contains(x0, tol=1e-9):
        worst = int(np.argmax(X.A @ x0 - X.b))
        raise ScenarioError(
            "system.x0",
            f"{_format_vector(x0)} is outside sets.X (violates constraint {worst}: "
            f"{_format_row(X.A[worst], states)} <= {X.b[worst]:g})",
        )

    task_data = _table(data["task"], "task")
    _check_keys(task_data, "task", _TASK_KEYS)
    horizon = _integer(task_data["horizon"], "task.horizon", minimum=1, maximum=MAX_TIME)
    spec = _string(task_data["spec"], "task.spec", nonempty=True)
    task = _parse_task(spec, states)
    if task.end > horizon:
        raise ScenarioError(
            "task.horizon",
            f"{horizon} is shorter than the task, which looks at instant {task.end}",
        )
    cost = _cost(task_data.get("cost", "quadratic"), "task.cost", inputs, states, horizon)
    regions = _regions(task_data.get("regions", {}), "task.regions", states)

    controller = _controller(data.get("controller", {}), "controller")
    simulation = _simulation(data.get("simulation", {}), "simulation")

    scenario = Scenario(
        name=name, system=system, X=X, U=U, W=W, x0=x0, horizon=horizon, task=task, cost=cost,
        controller=controller, simulation=simulation, regions=regions, source=dict(data),
    )
    try:
        scenario.normal_form  # noqa: B018 - computed once here, so a broken task fails early
    except SpecError as exc:
        raise ScenarioError("task.spec", str(exc)) from None
    _check_regions_meet(scenario, "task.spec")
    return scenario


# --------------------------------------------------------------------------- sections
def _discretised(system: Mapping[str, Any], A: np.ndarray, B: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of the discrete-time model: as given, or, with ``continuous = true``, the
    zero-order hold of ``ẋ = A x + B u`` over ``dt`` (:func:`stmpc.problem.system.discretise`).
    ``dt`` is required with ``continuous = true`` and rejected without it."""
    from stmpc.problem.system import discretise

    continuous = _boolean(system.get("continuous", False), "system.continuous")
    if not continuous:
        if "dt" in system:
            raise ScenarioError("system.dt", "given for a discrete-time model; set "
                                "system.continuous = true to discretise A and B with this "
                                "sampling time (zero-order hold)")
        return A, B
    if "dt" not in system:
        raise ScenarioError("system.dt", "required key is missing (the sampling time of the "
                            "zero-order hold, needed with system.continuous = true)")
    dt = _real(system["dt"], "system.dt")
    if dt <= 0:
        raise ScenarioError("system.dt", f"must be positive, got {dt:g}")
    A_d, B_d = discretise(A, B, dt)
    if not (np.all(np.isfinite(A_d)) and np.all(np.isfinite(B_d))):
        raise ScenarioError("system.A", f"the zero-order hold over dt = {dt:g} overflows "
                            "(e^(A dt) is not finite)")
    return A_d, B_d


def _units(value: Any, key: str, states: Sequence[str], inputs: Sequence[str]
           ) -> dict[str, str]:
    """``{name: unit}`` for plots: a table over state and input names (any subset), or a list
    with one unit per state, or per state then per input."""
    names = [*states, *inputs]
    if isinstance(value, list):
        if len(value) not in (len(states), len(names)):
            raise ScenarioError(key, f"expected a list of {len(states)} units (one per state "
                                f"{_list(states)}) or {len(names)} (states, then inputs "
                                f"{_list(inputs)}), got {len(value)}")
        return {name: _string(unit, f"{key}[{i}]")
                for i, (name, unit) in enumerate(zip(names, value, strict=False))}
    table = _table(value, key)
    for name in table:
        if name not in names:
            close = _closest(str(name), names)
            hint = f"; did you mean {close!r}?" if close else ""
            raise ScenarioError(_join(key, name), f"not a state or input name{hint} "
                                f"(states: {_list(states)}; inputs: {_list(inputs)})")
    return {str(name): _string(unit, _join(key, name)) for name, unit in table.items()}


def scenario_units(scenario: Scenario) -> dict[str, str]:
    """The units of ``[system] units`` of a scenario read from a file (``{}`` when none):
    ``{state or input name: unit}``."""
    system = (scenario.source or {}).get("system", {})
    if not isinstance(system, Mapping) or "units" not in system:
        return {}
    return _units(system["units"], "system.units", scenario.system.state_names,
                  scenario.system.input_names)


def _parse_task(spec: str, states: Sequence[str]) -> Task:
    """The parsed task; a parser error is re-raised on ``task.spec`` with its message."""
    from stmpc.spec.parser import parse_task

    try:
        return parse_task(spec, states)
    except SpecError as exc:
        raise ScenarioError("task.spec", str(exc)) from None


def _check_regions_meet(scenario: Scenario, key: str) -> None:
    """Raise on ``key`` unless every region a sub-task needs has a point in ``X``.

    For ``G[a,b] φ``: ``H^φ ∩ X ≠ ∅``; for ``φ1 U'[a,b] φ2`` (``F`` has ``φ1 = true``):
    ``H^{φ2} ∩ X ≠ ∅`` and ``H^{φ1} ∩ H^{φ2} ∩ X ≠ ∅``. A region is the union of the
    polyhedra of its DNF (:func:`stmpc.spec.regions.region_of`), empty iff every member is; an
    LP failure counts as "not empty" (the scenario is not rejected on a doubt).
    """
    form, names = scenario.normal_form, scenario.state_names
    for i, sub in enumerate(form.subtasks):
        part = _shorten(format_temporal(scenario.task.parts[sub.source], names), 80)
        if sub.kind == "G":
            if _misses(sub.keep, scenario):
                raise ScenarioError(key, f"in {part}: the region {_region_text(sub.keep, names)} "
                                    "has no point in sets.X, so the task can never be satisfied")
            continue
        if _misses(sub.reach, scenario):
            raise ScenarioError(key, f"in {part}: the region to reach "
                                f"{_region_text(sub.reach, names)} has no point in sets.X, so "
                                "the task can never be satisfied")
        if _misses(form.witness_formula(i), scenario):
            raise ScenarioError(
                key, f"in {part}: the regions {_region_text(sub.keep, names)} and "
                f"{_region_text(sub.reach, names)} have no common point in sets.X (both must hold "
                "at the instant the second is reached), so the task can never be satisfied")


def _check_full_dimensional(poly: HPolytope, key: str, names: Sequence[str]) -> None:
    """Raise unless ``poly`` (nonempty, bounded) contains a ball of diameter ``MIN_WIDTH``.

    A lower-dimensional ``W`` (zero width along some direction) makes every belief piece flat;
    the inward tolerances of DESIGN.md §3.9 assume full-dimensional sets, so it is rejected.
    """
    from scipy.optimize import linprog

    A, b = _unit_rows(poly.A, poly.b)
    if A is None or A.shape[0] == 0:
        return  # reported by _check_compact / the box checks
    dim = poly.dim
    c = np.zeros(dim + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=np.hstack([A, np.ones((A.shape[0], 1))]), b_ub=b,
                  bounds=[(None, None)] * dim + [(None, 1.0)], method="highs")
    if res.status != 0 or -res.fun >= MIN_WIDTH / 2:
        return
    width = max(2 * -res.fun, 0.0)
    thin = ""
    if poly.n_constraints == 2 * dim and np.allclose(np.abs(poly.A), np.vstack([np.eye(dim)] * 2)):
        widths = poly.b[:dim] + poly.b[dim:]
        i = int(np.argmin(widths))
        thin = f" (state {names[i]!r} has width {widths[i]:g})"
    raise ScenarioError(
        key, f"has no interior: its widest ball has diameter {width:g} < {MIN_WIDTH:g}{thin}. "
        "A lower-dimensional disturbance set is not supported (every belief piece would be flat "
        f"and the tolerances of DESIGN.md §3.9 fail); give every direction a width of at least "
        f"{MIN_WIDTH:g}, e.g. [-1e-6, 1e-6] instead of [0, 0]")


def _misses(formula: StateFormula, scenario: Scenario) -> bool:
    """Whether the region of ``formula`` has no point in ``X`` (see :func:`_check_regions_meet`)."""
    from stmpc.geometry.ops import is_empty

    try:  # the members {x : M_j x >= c_j} of the region's DNF
        members = [HPolytope(-d.coeffs, -d.bounds)
                   for d in region_of(formula, scenario.system.n).disjuncts]
    except SpecError as exc:  # too many disjuncts
        raise ScenarioError("task.spec", str(exc)) from None
    for member in members:
        P = scenario.X.intersect(member)
        try:
            if not is_empty(P):
                return False
        except SolverError:  # e.g. bounds beyond HiGHS' infinity (1e20): try with presolve
            if _feasibility(P) != "empty":
                return False
    return True


def _region_text(formula: StateFormula, names: Sequence[str]) -> str:
    return repr(_shorten(format_state_formula(formula, names), 80))


def _regions(value: Any, key: str, states: Sequence[str]) -> dict[str, str]:
    """``{name: state formula text}``; each text must parse as a state formula."""
    from stmpc.spec.parser import parse_state_formula

    table = _table(value, key)
    regions = {}
    for name, text in table.items():
        text = _string(text, f"{key}.{name}", nonempty=True)
        try:
            parse_state_formula(text, states)
        except SpecError as exc:
            raise ScenarioError(
                f"{key}.{name}", f"not a state formula over {_list(states)}: {exc}"
            ) from None
        regions[str(name)] = text
    return regions


def _cost(value: Any, key: str, inputs: Sequence[str], states: Sequence[str] = (),
          horizon: int = 0) -> Cost:
    """``"quadratic"``, ``"l1"`` or a table ``{type, R, Q, terminal, reference}`` /
    ``{type, weights}`` (the state terms are quadratic only)."""
    m = len(inputs)
    if isinstance(value, str):
        kind = _choice(value, key, COST_TYPES, what="cost type")
        return QuadraticInputCost() if kind == "quadratic" else L1InputCost()
    if not isinstance(value, Mapping):
        raise ScenarioError(
            key, f"expected \"quadratic\", \"l1\" or a table with a type, got {_type_name(value)}"
        )
    if "type" not in value:
        raise ScenarioError(f"{key}.type", "missing (expected \"quadratic\" or \"l1\")")
    kind = _choice(value["type"], f"{key}.type", COST_TYPES, what="cost type")
    if kind == "quadratic":
        _check_keys(value, key, {"type": True, "R": False, "Q": False, "terminal": False,
                                 "reference": False})
        R = None
        if "R" in value:
            R = _matrix(value["R"], f"{key}.R", (m, m),
                        f"rows and columns per input {_list(inputs)}")
            _check_symmetric_definite(R, f"{key}.R", strict=True)
        Q = _state_weight(value, "Q", key, states)
        P = _state_weight(value, "terminal", key, states)
        reference = None
        if "reference" in value:
            if Q is None and P is None:
                raise ScenarioError(f"{key}.reference", "a reference needs a state weight: "
                                    f"give {key}.Q or {key}.terminal too")
            reference = _reference(value["reference"], f"{key}.reference", states, horizon)
        return QuadraticInputCost(R, Q, P, reference)
    for name in ("Q", "terminal", "reference"):
        if name in value:
            raise ScenarioError(f"{key}.{name}", "an l1 cost weighs the inputs only (no state "
                                "terms); use type = \"quadratic\" for Q, terminal and reference")
    _check_keys(value, key, {"type": True, "weights": False})
    if "weights" not in value:
        return L1InputCost()
    weights = _vector(value["weights"], f"{key}.weights", m, f"one per input {_list(inputs)}")
    if np.any(weights < 0):
        raise ScenarioError(f"{key}.weights", f"must be nonnegative, got {_format_vector(weights)}")
    return L1InputCost(weights)


def _check_symmetric_definite(M: np.ndarray, key: str, strict: bool) -> None:
    """Raise on ``key`` unless ``M`` is symmetric and positive definite (``strict``) or
    semidefinite (eigenvalues ``≥ −1e-12·max|M|``)."""
    scale = max(1.0, float(np.abs(M).max())) if M.size else 1.0
    if not np.allclose(M, M.T, rtol=0.0, atol=1e-12 * scale):
        raise ScenarioError(key, "must be symmetric")
    try:
        smallest = float(np.linalg.eigvalsh(M).min())
    except np.linalg.LinAlgError:
        smallest = math.nan
    if strict and not smallest > 0.0:
        raise ScenarioError(key, f"must be positive definite (smallest eigenvalue {smallest:g})")
    if not strict and not smallest >= -1e-12 * scale:
        raise ScenarioError(key, f"must be positive semidefinite (smallest eigenvalue "
                            f"{smallest:g})")


def _state_weight(table: Mapping[str, Any], name: str, key: str, states: Sequence[str]
                  ) -> np.ndarray | None:
    """``table[name]`` as an ``(n, n)`` symmetric positive semidefinite matrix: a number
    ``s`` (``s·I``), a list of ``n`` numbers (the diagonal) or ``n`` rows; ``None`` if absent."""
    if name not in table:
        return None
    value, where, n = table[name], f"{key}.{name}", len(states)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        M = _as_float(value, where) * np.eye(n)
    elif isinstance(value, list) and value and all(not isinstance(v, list) for v in value):
        M = np.diag(_vector(value, where, n, f"the diagonal, one per state {_list(states)}"))
    else:
        M = _matrix(value, where, (n, n), f"rows and columns per state {_list(states)}; or a "
                    "number s for s·I, or a list of the diagonal")
    _check_symmetric_definite(M, where, strict=False)
    return M


def _reference(value: Any, key: str, states: Sequence[str], horizon: int) -> np.ndarray:
    """A state reference: ``n`` numbers (constant) or ``T + 1`` rows of ``n`` (one per
    instant ``0..T``)."""
    n = len(states)
    if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        return _matrix(value, key, (horizon + 1, n), f"one row per instant 0..{horizon}, one "
                       f"column per state {_list(states)}; or {n} numbers for a constant "
                       "reference")
    return _vector(value, key, n, f"one per state {_list(states)}; or {horizon + 1} rows, one "
                   f"per instant 0..{horizon}")


def _controller(value: Any, key: str) -> ControllerSettings:
    table = _table(value, key)
    _check_keys(table, key, _CONTROLLER_KEYS)
    fields: dict[str, Any] = {}
    if "K" in table:
        fields["K"] = _real(table["K"], f"{key}.K", minimum=0.0)
    if "T_max" in table:
        fields["T_max"] = _integer(table["T_max"], f"{key}.T_max", minimum=1, maximum=MAX_TIME)
    if "robust_first_step" in table:
        fields["robust_first_step"] = _boolean(table["robust_first_step"],
                                               f"{key}.robust_first_step")
    if "solver" in table:
        fields["solver"] = _choice(table["solver"], f"{key}.solver", SOLVERS, what="solver")
    if "time_limit" in table:
        limit = _real(table["time_limit"], f"{key}.time_limit")
        if limit <= 0:
            raise ScenarioError(f"{key}.time_limit", f"must be positive, got {limit:g}")
        if limit > MAX_TIME_LIMIT:
            raise ScenarioError(f"{key}.time_limit",
                                f"must be <= {MAX_TIME_LIMIT:g} s (SCIP's largest), got {limit:g}")
        fields["time_limit"] = limit
    if "gap" in table:
        fields["gap"] = _real(table["gap"], f"{key}.gap", minimum=0.0)
    if "interval_aware" in table:
        fields["interval_aware"] = _boolean(table["interval_aware"], f"{key}.interval_aware")
    if "interval_budget" in table:
        budget = _real(table["interval_budget"], f"{key}.interval_budget", minimum=0.0)
        if not np.isfinite(budget):
            raise ScenarioError(f"{key}.interval_budget", f"must be finite, got {budget:g}")
        fields["interval_budget"] = budget
    if "interval_budget_basis" in table:
        fields["interval_budget_basis"] = _choice(
            table["interval_budget_basis"], f"{key}.interval_budget_basis", BUDGET_BASES,
            what="budget basis")
    return ControllerSettings(**fields)


def _simulation(value: Any, key: str) -> SimulationSettings:
    table = _table(value, key)
    _check_keys(table, key, _SIMULATION_KEYS)
    fields: dict[str, Any] = {}
    if "disturbance" in table:
        fields["disturbance"] = _choice(table["disturbance"], f"{key}.disturbance",
                                        DISTURBANCE_MODELS, what="disturbance model")
    if "runs" in table:
        fields["runs"] = _integer(table["runs"], f"{key}.runs", minimum=1, maximum=MAX_INT)
    if "seed" in table:
        fields["seed"] = _integer(table["seed"], f"{key}.seed", minimum=0, maximum=MAX_INT)
    return SimulationSettings(**fields)


def _polytope(value: Any, key: str, names: Sequence[str], what: str) -> HPolytope:
    """A box ``{lower, upper}`` or a polytope ``{A, b}`` over the coordinates ``names``;
    nonempty and bounded."""
    table = _table(value, key)
    dim = len(names)
    per = f"one per {what} {_list(names)}"
    if "A" in table or "b" in table:
        _check_keys(table, key, {"A": True, "b": True}, other="lower/upper")
        b = _vector(table["b"], f"{key}.b", None, "one per constraint")
        A = _matrix(table["A"], f"{key}.A", (b.size, dim),
                    f"one row per entry of {key}.b, one column per {what} {_list(names)}")
        poly = HPolytope(A.reshape(b.size, dim), b)
        _check_compact(poly, key)
        return poly
    _check_keys(table, key, {"lower": True, "upper": True}, other="A/b")
    lower = _vector(table["lower"], f"{key}.lower", dim, per)
    upper = _vector(table["upper"], f"{key}.upper", dim, per)
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        i = int(bad[0])
        raise ScenarioError(
            key,
            f"lower > upper for {what} {names[i]!r} ({lower[i]:g} > {upper[i]:g}): "
            "the set is empty",
        )
    return HPolytope.box(lower, upper)


def _check_compact(poly: HPolytope, key: str) -> None:
    """Raise unless ``{x : A x <= b}`` is nonempty and bounded along ``±e_i`` for every ``i``.

    Emptiness: the feasibility LP ``min 0 s.t. A x <= b``. Boundedness: ``min ±x_i`` for each
    axis; a polyhedron bounded along every ``±e_i`` lies in a box, hence is bounded.
    """
    from scipy.optimize import linprog

    dim = poly.dim
    if poly.n_constraints == 0:
        raise ScenarioError(key, "has no constraint: the set is unbounded")
    A, b = _unit_rows(poly.A, poly.b)
    if A is None:
        raise ScenarioError(key, "a zero row of A has a negative entry of b (0 <= b fails): "
                            "the set is empty")
    if A.shape[0] == 0:
        raise ScenarioError(key, "every row of A is zero: the set is unbounded")
    free = [(None, None)] * dim
    feasible = linprog(np.zeros(dim), A_ub=A, b_ub=b, bounds=free, method="highs")
    if feasible.status == 2:
        raise ScenarioError(key, "the constraints A x <= b have no solution: the set is empty")
    for i in range(dim):
        for sign, word in ((1.0, "below"), (-1.0, "above")):
            c = np.zeros(dim)
            c[i] = sign
            res = linprog(c, A_ub=A, b_ub=b, bounds=free, method="highs")
            if res.status == 3:
                raise ScenarioError(
                    key, f"the set is unbounded (coordinate {i} is not bounded {word})"
                )


def _feasibility(poly: HPolytope) -> str:
    """``"empty"``, ``"point"`` or ``"unknown"``: SciPy's HiGHS (presolve on) on the unit rows."""
    from scipy.optimize import linprog

    A, b = _unit_rows(poly.A, poly.b)
    if A is None:
        return "empty"
    if A.shape[0] == 0:
        return "point"
    res = linprog(np.zeros(poly.dim), A_ub=A, b_ub=b, bounds=[(None, None)] * poly.dim,
                  method="highs")
    return {0: "point", 2: "empty"}.get(res.status, "unknown")


def _unit_rows(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
    """The rows of ``A x <= b`` scaled to unit norm, zero rows dropped (``A = None`` when a
    zero row reads ``0 <= b_i < 0``). Rows are first divided by their largest entry, so
    coefficients near 1e308 or 1e-300 neither overflow nor vanish."""
    scale = np.abs(A).max(axis=1) if A.size else np.zeros(A.shape[0])
    zero = scale == 0.0
    if np.any(b[zero] < 0.0):
        return None, b
    A, b = A[~zero] / scale[~zero, None], b[~zero] / scale[~zero]
    norms = np.linalg.norm(A, axis=1)
    return A / norms[:, None], b / norms


# --------------------------------------------------------------------------- values
def _check_keys(table: Mapping[str, Any], key: str, spec: Mapping[str, bool],
                other: str | None = None) -> None:
    """Missing required keys and unknown keys (with the closest allowed name) are errors."""
    for name in table:
        if name not in spec:
            hint = ""
            close = _closest(str(name), list(spec))
            if close:
                hint = f"; did you mean {close!r}?"
            elif other is not None:
                hint = f"; use either {_list(spec)} or {other}, not both"
            raise ScenarioError(
                _join(key, name), f"unknown key{hint} (allowed: {_list(spec)})"
            )
    for name, required in spec.items():
        if required and name not in table:
            raise ScenarioError(_join(key, name), "required key is missing")


def _closest(word: str, allowed: Sequence[str]) -> str | None:
    """The allowed name closest to ``word`` (case-insensitive, difflib ratio >= 0.6), if any."""
    lowered = {name.lower(): name for name in allowed}
    close = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.6)
    return lowered[close[0]] if close else None


def _check_finite(value: Any, key: str) -> None:
    """NaN and ±inf are rejected anywhere in the file (depth-first, without recursion, so a
    deeply nested list cannot exhaust the stack)."""
    stack = [(key, value)]
    while stack:
        key, value = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            raise ScenarioError(key or "<root>", f"must be a finite number, got {value}")
        if isinstance(value, Mapping):
            stack.extend((_join(key, name), item) for name, item in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend((f"{key}[{i}]", item) for i, item in reversed(list(enumerate(value))))


def _table(value: Any, key: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(key, f"expected a table, got {_type_name(value)}")
    return value


def _string(value: Any, key: str, nonempty: bool = False) -> str:
    if not isinstance(value, str):
        raise ScenarioError(key, f"expected a string, got {_type_name(value)}")
    if nonempty and not value.strip():
        raise ScenarioError(key, "must not be empty")
    return value


def _boolean(value: Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(key, f"expected true or false, got {_type_name(value)}")
    return value


def _real(value: Any, key: str, minimum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(key, f"expected a number, got {_type_name(value)}")
    number = _as_float(value, key)
    if minimum is not None and number < minimum:
        raise ScenarioError(key, f"must be >= {minimum:g}, got {number:g}")
    return number


def _as_float(value: int | float, key: str) -> float:
    """``float(value)``; an integer beyond the float range is an error on ``key``."""
    try:
        return float(value)
    except OverflowError:
        raise ScenarioError(
            key, f"must be a finite number, got {_type_name(value)}, too large for a float"
        ) from None


def _integer(value: Any, key: str, minimum: int | None = None, maximum: int = MAX_INT) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(key, f"expected an integer, got {_type_name(value)}")
    if minimum is not None and value < minimum:
        raise ScenarioError(key, f"must be >= {minimum}, got {_shown(value)}")
    if value > maximum:
        raise ScenarioError(key, f"must be <= {maximum}, got {_shown(value)}")
    return int(value)


def _choice(value: Any, key: str, choices: Sequence[str], what: str) -> str:
    if not isinstance(value, str):
        raise ScenarioError(key, f"expected a string ({_list(choices)}), got {_type_name(value)}")
    if value not in choices:
        close = _closest(value, list(choices))
        hint = f"; did you mean {close!r}?" if close else ""
        raise ScenarioError(
            key, f"unknown {what} {_shown(value)}{hint} (expected one of {_list(choices)})"
        )
    return value


def _names(value: Any, key: str, what: str) -> list[str]:
    """A nonempty list of distinct identifiers, none a task-language keyword."""
    if not isinstance(value, list) or not value:
        raise ScenarioError(
            key, f"expected a nonempty list of {what} names, got {_describe(value)}"
        )
    seen: set[str] = set()
    for i, name in enumerate(value):
        if not isinstance(name, str):
            raise ScenarioError(f"{key}[{i}]", f"expected a name (string), got {_type_name(name)}")
        if not name.isidentifier():
            raise ScenarioError(
                f"{key}[{i}]",
                f"{_shown(name)} is not a valid name "
                "(letters, digits and _, not starting with a digit)",
            )
        if name in TASK_KEYWORDS:
            raise ScenarioError(
                f"{key}[{i}]",
                f"{name!r} is a keyword of the task language ({_list(sorted(TASK_KEYWORDS))})",
            )
        if name in seen:
            raise ScenarioError(f"{key}[{i}]", f"duplicate {what} name {name!r}")
        seen.add(name)
    return list(value)


def _vector(value: Any, key: str, size: int | None, what: str) -> np.ndarray:
    """A list of numbers of length ``size`` (any length if ``None``) as a float array."""
    count = "" if size is None else f"{size} "
    expected = f"a list of {count}numbers ({what})"
    if not isinstance(value, list):
        raise ScenarioError(key, f"expected {expected}, got {_type_name(value)}")
    for i, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise ScenarioError(f"{key}[{i}]", f"expected a number, got {_type_name(item)}")
    if size is not None and len(value) != size:
        raise ScenarioError(key, f"expected {expected}, got {len(value)} numbers")
    return np.array([_as_float(item, f"{key}[{i}]") for i, item in enumerate(value)], dtype=float)


def _matrix(value: Any, key: str, shape: tuple[int, int], what: str) -> np.ndarray:
    """A list of rows (lists of numbers) of the given shape as a float array."""
    rows, cols = shape
    expected = f"a {rows}x{cols} matrix as a list of {rows} rows ({what})"
    if not isinstance(value, list) or any(not isinstance(row, list) for row in value):
        raise ScenarioError(key, f"expected {expected}, got {_describe(value)}")
    if len(value) != rows:
        raise ScenarioError(key, f"expected {expected}, got {len(value)} rows")
    for i, row in enumerate(value):
        for j, item in enumerate(row):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise ScenarioError(
                    f"{key}[{i}][{j}]", f"expected a number, got {_type_name(item)}"
                )
        if len(row) != cols:
            raise ScenarioError(f"{key}[{i}]", f"expected {cols} columns ({what}), got {len(row)}")
    entries = [[_as_float(item, f"{key}[{i}][{j}]") for j, item in enumerate(row)]
               for i, row in enumerate(value)]
    return np.array(entries, dtype=float).reshape(rows, cols)


# --------------------------------------------------------------------------- formatting
def _join(prefix: str, name: object) -> str:
    return f"{prefix}.{name}" if prefix else str(name)


def _list(names: Sequence[str] | Mapping[str, Any]) -> str:
    return ", ".join(str(n) for n in names)


def _type_name(value: Any) -> str:
    names = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
             list: "a list"}
    for kind, label in names.items():
        if type(value) is kind and kind is int and abs(value) >= 10**20:
            return _shown(value)
        if type(value) is kind:
            return f"{label} ({_shown(value)})" if kind is not list else label
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


def _shown(value: Any) -> str:
    """A short ``repr``: an integer of more than 20 digits by its size, long text cut."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        sign = "a negative" if value < 0 else "an"
        return f"{sign} integer of about {int(value.bit_length() * math.log10(2))} digits"
    return _shorten(repr(value), 60)


def _shorten(text: str, limit: int) -> str:
    """``text``, cut to ``limit`` characters with an ellipsis and the full length."""
    return text if len(text) <= limit else f"{text[: limit - 20]}... ({len(text)} characters)"


def _describe(value: Any) -> str:
    if isinstance(value, list):
        if not value:
            return "an empty list"
        return f"a list whose first entry is {_type_name(value[0])}"
    return _type_name(value)


def _format_vector(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _format_row(row: np.ndarray, names: Sequence[str]) -> str:
    terms = [f"{c:g}*{n}" for c, n in zip(row, names, strict=True) if c != 0]
    return " + ".join(terms) if terms else "0"
