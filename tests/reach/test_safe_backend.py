"""Safe readings of set-operation failures (reach/safe_backend.py)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from stmpc.errors import SolverError
from stmpc.geometry import cdd_adapter, exact, ops
from stmpc.geometry.lp import maximize_many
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


# ---------------------------------------------------------------------------------------------
# every exception type, not only SolverError (issue: ValueError escaped from minkowski_sum)


class _Raising(PythonBackend):
    """Every operation raises the exception given at construction."""

    def __init__(self, A, B, W, exc):
        super().__init__(A, B, W)
        self.exc = exc

    def _fail(self, *args, **kwargs):
        raise self.exc

    step = split = has_interior = is_empty = is_covered = intersection = contains = _fail


@pytest.mark.parametrize("exc", [
    ValueError("vertices: the polyhedron is unbounded"),
    TypeError("unsupported operand type(s) for @: 'NoneType' and 'float'"),
    ArithmeticError("exact double description failed"),
    np.linalg.LinAlgError("Singular matrix"),
    SolverError("cdd double description failed for every row order"),
])
def test_no_exception_escapes_and_each_is_recorded(exc):
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    W = HPolytope.box([-0.05, -0.05], [0.05, 0.05])
    safe = SafeBackend(_Raising(A, B, W, exc), A, B, W)
    P = HPolytope.box([0.0, 0.0], [1.0, 1.0])
    assert safe.is_covered(P, [HPolytope.box([-5, -5], [5, 5])]) is False
    assert safe.has_interior(P) is True
    assert safe.is_empty(P) is False
    assert safe.contains(P, np.array([0.5, 0.5])) is False
    both = safe.intersection(P, HPolytope.box([0.5, 0.5], [2.0, 2.0]))
    assert both.n_constraints == 8
    assert safe.split(P, [HPolytope.box([0.5, -9], [9, 9])])[0] is not None
    image = safe.step(P, np.array([0.2]))
    exact = PythonBackend(A, B, W).step(P, np.array([0.2]))
    assert ops.is_subset(exact, image)
    faults = safe.drain_faults()
    assert len(faults) >= 7
    assert all(type(exc).__name__ in f for f in faults if not f.startswith("split"))
    assert any("belief enlarged" in f for f in faults)


def test_step_with_failing_lps_enlarges_the_belief_to_the_whole_space(monkeypatch):
    from stmpc.reach import safe_backend

    def broken(*args, **kwargs):
        raise SolverError("injected LP failure")

    A = np.eye(2)
    W = HPolytope.box([-0.1, -0.1], [0.1, 0.1])
    safe = SafeBackend(_Raising(A, A, W, SolverError("step failed")), A, A, W)
    monkeypatch.setattr(safe_backend, "maximize_many", broken)
    image = safe.step(HPolytope(np.array([[1.0, 1.0], [-1.0, 0], [0, -1.0]]), np.ones(3)),
                      np.zeros(2))
    assert image.n_constraints == 0  # R^n: an outer approximation of anything
    faults = safe.drain_faults()
    assert any("whole space" in f for f in faults)


# ---------------------------------------------------------------------------------------------
# the real failing inputs (tests/geometry/data/cdd_failures.npz) through the safe backend


def _failure_case(name):
    data = np.load(Path(__file__).parents[1] / "geometry" / "data" / "cdd_failures.npz")
    return HPolytope(data[f"{name}_A"], data[f"{name}_b"])


OCTAHEDRON = HPolytope(np.array(list(itertools.product([-1.0, 1.0], repeat=3))),
                       np.full(8, 0.02))


@pytest.mark.parametrize("name", ["octahedral_piece", "lost_vertices"])
def test_real_failing_pieces_step_exactly_without_a_fault(name):
    P = _failure_case(name)
    M = np.array([[0.9, 0.2, 0.0], [-0.1, 0.8, 0.3], [0.05, 0.0, 1.1]])
    B = np.eye(3)[:, :1]
    safe = SafeBackend(PythonBackend(M, B, OCTAHEDRON), M, B, OCTAHEDRON)
    image = safe.step(P, np.array([0.1]))
    assert safe.drain_faults() == []
    A, b, _ = ops.unit_rows(P)
    V, _, _ = exact.h_to_v(A, b)
    reach = (V @ M.T + B @ [0.1])[:, None, :] + ops.vertices(OCTAHEDRON)[None]
    assert np.all(ops.contains_point(image, reach.reshape(-1, 3), tol=1e-8))


def test_real_failing_piece_with_cdd_broken_gives_a_recorded_outer_box(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("Numerical inconsistency is found")

    def no_exact(*args, **kwargs):
        raise ArithmeticError("injected")

    monkeypatch.setattr(cdd_adapter, "_run_cdd", broken)
    monkeypatch.setattr(exact, "h_to_v", no_exact)
    P = _failure_case("octahedral_piece")
    M = np.eye(3)
    B = np.eye(3)[:, :1]
    safe = SafeBackend(PythonBackend(M, B, OCTAHEDRON), M, B, OCTAHEDRON)
    image = safe.step(P, np.array([0.0]))
    faults = safe.drain_faults()
    assert len(faults) == 1 and "SolverError" in faults[0] and "bounding box" in faults[0]
    h, _ = maximize_many(P.A, P.b, np.vstack([np.eye(3), -np.eye(3)]))  # LPs only
    lo, hi = -h[3:], h[:3]
    assert np.all(ops.contains_point(image, np.array([lo - 0.02, hi + 0.02]), tol=1e-9))
    assert safe.is_covered(P, [HPolytope.box(lo - 1, hi + 1)]) is False
    assert "is_covered" in safe.drain_faults()[0]
