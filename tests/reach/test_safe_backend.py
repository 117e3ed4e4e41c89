"""Safe readings of set-operation failures (reach/safe_backend.py)."""

from __future__ import annotations

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.reach.python_backend import PythonBackend
from stmpc.reach.safe_backend import SafeBackend


class _Failing(PythonBackend):
    """Every LP-backed operation fails."""

    def _fail(self, *args, **kwargs):
        raise SolverError("injected")

    step = split = has_interior = is_empty = is_covered = _fail


def _backend():
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    W = HPolytope.box([-0.05, -0.05], [0.05, 0.05])
    return SafeBackend(_Failing(A, B, W), A, B, W), PythonBackend(A, B, W)


def test_failures_take_the_careful_reading_and_are_recorded():
    safe, _ = _backend()
    P = HPolytope.box([0.0, 0.0], [1.0, 1.0])
    assert safe.is_covered(P, [HPolytope.box([-5, -5], [5, 5])]) is False
    assert safe.has_interior(P) is True
    assert safe.is_empty(P) is False
    parts = safe.split(P, [HPolytope.box([0.5, -9], [9, 9])])
    assert parts[0] is not None
    faults = safe.drain_faults()
    assert len(faults) >= 4 and all("injected" in f for f in faults)
    assert safe.drain_faults() == []


def test_step_fallback_is_an_outer_approximation():
    safe, exact_backend = _backend()
    P = HPolytope(np.array([[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]]), np.array([1.0, 0.0, 0.0]))
    u = np.array([0.3])
    outer = safe.step(P, u)
    exact = exact_backend.step(P, u)
    assert ops.is_subset(exact, outer)
    assert not ops.is_subset(outer, exact)  # a box around a triangle-based set: strictly bigger
    assert safe.drain_faults()
