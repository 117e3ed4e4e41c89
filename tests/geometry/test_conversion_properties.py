"""Property tests: vertex/facet conversions agree with the exact-rational reference.

Random polytopes of every family in ``property_families`` (nearly parallel, duplicated and zero
rows, 100+ rows, flat), 2–4-D in the default suite and 2–6-D with more seeds in the ``slow``
suite. The reference is :mod:`stmpc.geometry.exact` on the float input as given, so every
disagreement beyond rounding is a conversion error.
"""

from __future__ import annotations

import numpy as np
import pytest
from property_families import ALL, exact_vertices, outside, support_gap

from stmpc.geometry import cdd_adapter, ops
from stmpc.geometry.polytope import HPolytope


def _tol(*arrays: np.ndarray) -> float:
    """The conversions' tolerance: 1e-9 relative to the coordinates (cdd_adapter.EPS)."""
    return 1e-9 * max([1.0] + [float(np.abs(X).max(initial=0.0)) for X in arrays])


def _cases(dims, seeds, families):
    return [pytest.param(name, n, s, id=f"{name}-{n}d-{s}")
            for name in families for n in dims for s in seeds
            if not (name == "many_rows" and n > 4)]


def check_vertices(name: str, n: int, seed: int) -> None:
    rng = np.random.default_rng(1000 * n + seed)
    P, _, _ = ALL[name](rng, n)
    ref = exact_vertices(P)
    V = ops.vertices(HPolytope(P.A, P.b))
    tol = _tol(V, ref)
    assert outside(P.A, P.b, V) <= tol  # nothing outside P
    assert support_gap(ref, P.A, P.b, V) <= 10 * tol  # no vertex lost
    R = ops.remove_redundancy(HPolytope(P.A, P.b), method="vertices")  # the exact route
    assert R.vertices is not None
    assert outside(R.A, R.b, ref) <= tol  # R ⊇ P
    assert outside(P.A, P.b, exact_vertices(R)) <= tol  # R ⊆ P


def check_facets(name: str, n: int, seed: int) -> None:
    rng = np.random.default_rng(2000 * n + seed)
    P, _, _ = ALL[name](rng, n)
    ref = exact_vertices(P)
    tol = _tol(ref)
    A, b = cdd_adapter.v_to_h(ref)
    assert outside(A, b, ref) <= tol  # every input point inside the facets
    assert outside(P.A, P.b, exact_vertices(HPolytope(A, b))) <= 10 * tol  # no facet lost
    A2, b2 = cdd_adapter.canonical_h(P.A, P.b)
    assert outside(A2, b2, ref) <= tol  # nothing of P cut off
    assert outside(P.A, P.b, exact_vertices(HPolytope(A2, b2))) <= tol  # nothing added


@pytest.mark.parametrize(("name", "n", "seed"), _cases([2, 3, 4], [0, 1], ALL))
def test_vertices_match_the_exact_reference(name, n, seed):
    check_vertices(name, n, seed)


@pytest.mark.parametrize(("name", "n", "seed"), _cases([2, 3, 4], [0], ALL))
def test_facets_and_canonical_forms_match_the_exact_reference(name, n, seed):
    check_facets(name, n, seed)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "n", "seed"), _cases([2, 3, 4, 5, 6], range(2, 5), ALL))
def test_vertices_match_the_exact_reference_many(name, n, seed):
    check_vertices(name, n, seed)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "n", "seed"),
                         _cases([5, 6], range(2), ["plain", "duplicated_zero"]))
def test_facets_match_the_exact_reference_high_dimension(name, n, seed):
    check_facets(name, n, seed)
