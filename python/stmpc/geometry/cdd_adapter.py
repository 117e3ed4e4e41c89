"""Vertex/facet conversion and variable elimination through pycddlib (the only `cdd` importer).

pycddlib-standalone 3.0 runs the double description method in floating point. It is exact up
to rounding, but can stop with "numerical inconsistency" on a few inputs (about 1% of random
3-D/4-D hulls in our tests); every conversion is therefore retried with other row orders
before it gives up with :class:`~stmpc.errors.SolverError`, and vertices that violate the
inequalities are treated as such a failure. Its V → H conversion silently loses facets on
large point sets, so hulls of points go through :mod:`stmpc.geometry.qhull_adapter`;
:func:`v_to_h` is kept for small inputs and cross-checks.

cdd's H-format is the array ``[b  −A]`` meaning ``b − A x ≥ 0`` (rows in ``lin_set`` are
equalities); its V-format is ``[t  v]`` with ``t = 1`` for a point and ``t = 0`` for a ray
(a line when in ``lin_set``).
"""

from __future__ import annotations

import numpy as np

from stmpc.errors import SolverError

_ORDERS = (None, "MAX_INDEX", "MIN_INDEX", "LEX_MAX", "MIN_CUTOFF")


def _cdd():
    import cdd

    return cdd


def _polyhedron(array: list, generator: bool, valid=None):
    """Run double description on ``array``, retrying other row orders on numerical failure.

    ``valid(poly)`` (optional) rejects a result that came back inconsistent.
    """
    cdd = _cdd()
    rep = cdd.RepType.GENERATOR if generator else cdd.RepType.INEQUALITY
    last: object = None
    for order in _ORDERS:
        try:
            mat = cdd.matrix_from_array(array, rep_type=rep)
            row_order = None if order is None else getattr(cdd.RowOrderType, order)
            poly = cdd.polyhedron_from_matrix(mat, row_order=row_order)
        except RuntimeError as err:  # "Numerical inconsistency is found"
            last = err
            continue
        if valid is None or valid(poly):
            return poly
        last = "a generator violates the inequalities"
    raise SolverError(f"cdd double description failed for every row order: {last}")


def _h_array(A: np.ndarray, b: np.ndarray) -> list:
    return np.hstack([b.reshape(-1, 1), -A]).tolist()


def _split_h(array: list, lin_set, n: int, tol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """cdd H-rows → ``(A, b)`` with equalities as two inequalities and trivial rows dropped.

    A row ``0·x ≤ b`` with ``b ≥ 0`` is dropped; one with ``b < 0`` is kept (it makes the set
    empty, as it should).
    """
    if not array:
        return np.zeros((0, n)), np.zeros(0)
    M = np.array(array, dtype=float)
    b, A = M[:, 0], -M[:, 1:]
    lin = np.zeros(len(M), dtype=bool)
    if lin_set:
        lin[list(lin_set)] = True
    A = np.vstack([A, -A[lin]])
    b = np.concatenate([b, -b[lin]])
    trivial = (np.abs(A).max(axis=1) <= tol) & (b >= 0)
    return A[~trivial], b[~trivial]


def h_to_v(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Generators of ``{x : A x ≤ b}``: ``(points (k, n), rays (r, n), lines (l, n))``.

    The polyhedron is ``conv(points) + cone(rays) + span(lines)``; a bounded polytope has no
    rays or lines, an empty one has no generator at all. Points are the vertices (minimal).
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    n = A.shape[1]
    if A.shape[0] == 0:
        eye = np.eye(n)
        return np.zeros((1, n)), np.zeros((0, n)), eye
    scale = 1e-7 * max(1.0, float(np.abs(b).max(initial=0.0)))

    def points_inside(poly) -> bool:
        G = np.array(_cdd().copy_generators(poly).array, dtype=float).reshape(-1, n + 1)
        pts = G[G[:, 0] > 0.5, 1:]
        return bool(np.all(pts @ A.T <= b + scale * np.linalg.norm(A, axis=1)))

    poly = _polyhedron(_h_array(A, b), generator=False, valid=points_inside)
    gen = _cdd().copy_generators(poly)
    if not gen.array:
        return np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n))
    G = np.array(gen.array, dtype=float)
    lin = np.zeros(len(G), dtype=bool)
    if gen.lin_set:
        lin[list(gen.lin_set)] = True
    point = G[:, 0] > 0.5
    return G[point & ~lin, 1:], G[~point & ~lin, 1:], G[~point & lin, 1:]


def v_to_h(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` with ``conv(points) = {x : A x ≤ b}``; ``points`` has shape ``(k, n)``, ``k ≥ 1``.

    A lower-dimensional hull (a point, a segment, …) comes back with its affine hull as pairs
    of opposite inequalities. Rows are not normalised.
    """
    V = np.asarray(points, dtype=float)
    k, n = V.shape
    if k == 0:
        raise ValueError("v_to_h needs at least one point")
    poly = _polyhedron(np.hstack([np.ones((k, 1)), V]).tolist(), generator=True)
    ineq = _cdd().copy_inequalities(poly)
    return _split_h(ineq.array, ineq.lin_set, n)


def canonical_h(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimal H-representation of ``{x : A x ≤ b}`` (cdd ``matrix_canonicalize``).

    Redundant rows are removed and implicit equalities found; equalities are returned as pairs
    of inequalities. Works for unbounded polyhedra too. An empty polyhedron may come back with
    a row ``0·x ≤ b``, ``b < 0``.
    """
    cdd = _cdd()
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    n = A.shape[1]
    if A.shape[0] == 0:
        return A.copy(), b.copy()
    mat = cdd.matrix_from_array(_h_array(A, b), rep_type=cdd.RepType.INEQUALITY)
    try:
        cdd.matrix_canonicalize(mat)
    except RuntimeError as err:
        raise SolverError(f"cdd canonicalisation failed: {err}") from err
    return _split_h(mat.array, mat.lin_set, n)


def eliminate(A: np.ndarray, b: np.ndarray, drop: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Project ``{x : A x ≤ b}`` along the coordinates ``drop`` (cdd ``block_elimination``).

    Returns ``(A', b')`` over the remaining coordinates in their original order; the result may
    contain redundant rows.
    """
    cdd = _cdd()
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    n = A.shape[1]
    mat = cdd.matrix_from_array(_h_array(A, b), rep_type=cdd.RepType.INEQUALITY)
    try:
        out = cdd.block_elimination(mat, {j + 1 for j in drop})
    except RuntimeError as err:
        raise SolverError(f"cdd block elimination failed: {err}") from err
    width = n - len(set(drop))
    if not out.array:
        return np.zeros((0, width)), np.zeros(0)
    M = np.array(out.array, dtype=float)
    if M.shape[1] == n + 1:  # some versions keep zero columns for eliminated variables
        keep = [0] + [j + 1 for j in range(n) if j not in set(drop)]
        M = M[:, keep]
    return _split_h(M.tolist(), out.lin_set, width)
