"""Problems in Python without TOML: :func:`Problem`, :class:`Box`, :class:`Polytope`,
:class:`Quadratic`, :class:`L1`.

Each argument is turned into the entry of the scenario format it stands for (module docstring
of :mod:`stmpc.problem.validation`) and the whole goes through the file loader's
validation, so errors name the same dotted keys (``sets.W.upper``, ``task.spec``, …).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from stmpc.errors import ScenarioError
from stmpc.geometry.polytope import HPolytope
from stmpc.problem.system import LinearSystem


@dataclass(frozen=True)
class Box:
    """The axis-aligned box ``{v : lower ≤ v ≤ upper}``."""

    lower: Sequence[float]
    upper: Sequence[float]

    def to_entry(self) -> dict[str, list[float]]:
        """The scenario-format entry ``{lower = [...], upper = [...]}``."""
        return {"lower": _floats(self.lower), "upper": _floats(self.upper)}


@dataclass(frozen=True)
class Polytope:
    """The polytope ``{v : A v ≤ b}`` (bounded and nonempty, checked by the loader)."""

    A: Sequence[Sequence[float]]
    b: Sequence[float]

    def to_entry(self) -> dict[str, list]:
        """The scenario-format entry ``{A = [[...]], b = [...]}``."""
        return {"A": np.asarray(self.A, dtype=float).tolist(), "b": _floats(self.b)}


@dataclass(frozen=True)
class Quadratic:
    """The quadratic cost ``Σ_k u_kᵀ R u_k + Σ_{k≥1} (x_k − r_k)ᵀ Q (x_k − r_k) + (x_T − r_T)ᵀ
    P (x_T − r_T)`` (:mod:`stmpc.problem.cost`).

    ``R`` symmetric positive definite (default ``I``); ``Q`` and ``terminal`` (``P``)
    symmetric positive semidefinite ``(n, n)``, or a number ``s`` (``s·I``) or the diagonal
    (default: no state term); ``reference`` ``r``: ``n`` numbers or ``T + 1`` rows (default
    the origin; needs ``Q`` or ``terminal``). Validated by the loader (``task.cost.Q``, …).
    """

    R: Sequence[Sequence[float]] | None = None
    Q: Sequence[Sequence[float]] | Sequence[float] | float | None = None
    terminal: Sequence[Sequence[float]] | Sequence[float] | float | None = None
    reference: Sequence[Sequence[float]] | Sequence[float] | None = None

    def to_entry(self) -> dict[str, Any] | str:
        """The scenario-format ``task.cost`` entry."""
        entry: dict[str, Any] = {"type": "quadratic"}
        for name in ("R", "Q", "terminal", "reference"):
            value = getattr(self, name)
            if value is not None:
                entry[name] = _plain(value)
        return "quadratic" if len(entry) == 1 else entry


@dataclass(frozen=True)
class L1:
    """The input cost ``Σ_t Σ_i w_i |u_{t,i}|`` (default weights 1)."""

    weights: Sequence[float] | None = None

    def to_entry(self) -> dict[str, Any] | str:
        """The scenario-format ``task.cost`` entry."""
        return "l1" if self.weights is None else {"type": "l1", "weights": _floats(self.weights)}


SetLike = Box | Polytope | HPolytope


def Problem(*, system: LinearSystem | tuple, X: SetLike, U: SetLike, W: SetLike,  # noqa: N802
            x0: Sequence[float], task: str, horizon: int, cost: Quadratic | L1 | None = None,
            name: str = "problem", description: str | None = None,
            regions: Mapping[str, str] | None = None,
            controller: Mapping[str, Any] | None = None,
            simulation: Mapping[str, Any] | None = None):
    """The :class:`~stmpc.problem.scenario.Scenario` of ``x_{t+1} = A x + B u + w`` on
    ``X``, ``U``, ``W`` with the STL ``task`` (the task language of :mod:`stmpc.spec`) over
    ``0..horizon``.

    ``system``: a :class:`~stmpc.problem.system.LinearSystem` (its state and input names are
    the names the task uses) or a pair ``(A, B)`` (states then named ``x1..xn``, inputs
    ``u1..um``). ``controller`` and ``simulation``: the entries of those tables (``K``,
    ``T_max``, ``robust_first_step``, ``solver``, …; ``disturbance``, ``runs``, ``seed``).
    Raises :class:`~stmpc.errors.ScenarioError` exactly as the file loader does.
    """
    from stmpc.problem.validation import scenario_from_dict

    if isinstance(system, LinearSystem):
        A, B = system.A, system.B
        states, inputs = list(system.state_names), list(system.input_names)
    else:
        try:
            A, B = (np.atleast_2d(np.asarray(M, dtype=float)) for M in system)
        except (TypeError, ValueError) as err:
            raise ScenarioError("system", f"expected a LinearSystem or a pair (A, B): {err}"
                                ) from None
        states = [f"x{i + 1}" for i in range(A.shape[0])]
        inputs = [f"u{j + 1}" for j in range(B.shape[1])]
    data: dict[str, Any] = {
        "name": name,
        "system": {"states": states, "inputs": inputs, "A": A.tolist(), "B": B.tolist(),
                   "x0": _floats(x0)},
        "sets": {"X": _set_entry(X, "X"), "U": _set_entry(U, "U"), "W": _set_entry(W, "W")},
        "task": {"horizon": horizon, "spec": task},
    }
    if description is not None:
        data["description"] = description
    if cost is not None:
        data["task"]["cost"] = cost.to_entry()
    if regions:
        data["task"]["regions"] = dict(regions)
    if controller:
        data["controller"] = dict(controller)
    if simulation:
        data["simulation"] = dict(simulation)
    return scenario_from_dict(data, source="<python>")


def _set_entry(value: SetLike, key: str) -> dict[str, list]:
    if isinstance(value, HPolytope):
        return {"A": value.A.tolist(), "b": value.b.tolist()}
    if isinstance(value, Box | Polytope):
        return value.to_entry()
    raise ScenarioError(f"sets.{key}", "expected stmpc.Box, stmpc.Polytope or an HPolytope, "
                        f"got {type(value).__name__}")


def _plain(value: Any) -> Any:
    """A number, a list or a list of lists of floats, as the TOML format has them (what is
    neither is left for the loader to reject)."""
    if isinstance(value, bool | str):
        return value
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return value
    return float(array) if array.ndim == 0 else array.tolist()


def _floats(values: Sequence[float]) -> list[float]:
    return np.asarray(values, dtype=float).reshape(-1).tolist()
