"""Facets of the convex hull of a point set through Qhull (SciPy): the only ``scipy.spatial`` user.

pycddlib's floating-point double description is reliable for H → V on the small systems this
project builds, but its V → H silently loses facets on large point sets (a 4-D Minkowski sum of
5 700 vertex sums came back with 14 of its ~1 000 facets), and it is slower than Qhull for
every size we measured (2-D, 8 points: 55 µs vs 73 µs; 4-D, 60 points: 0.2 ms vs 7 ms). Hulls
of full-dimensional point sets are therefore computed here; lower-dimensional sets are first
expressed in their affine hull by the caller.
"""

from __future__ import annotations

import numpy as np

from stmpc.errors import SolverError


def hull(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, b, extreme)`` with ``conv(points) = {z : A z ≤ b}`` for points ``(k, d)``, ``d ≥ 2``.

    The points must span ``R^d``. Rows have unit norm; coplanar simplicial facets are merged
    (up to rounding, duplicates are harmless). ``extreme`` indexes the points that are vertices.
    """
    from scipy.spatial import ConvexHull, QhullError

    Z = np.asarray(points, dtype=float)
    try:
        h = ConvexHull(Z)
    except QhullError:
        try:  # nearly degenerate input: Qhull's exact-merge mode, no joggling
            h = ConvexHull(Z, qhull_options="Qt Qbb Qc Q12")
        except QhullError as err:
            raise SolverError(f"Qhull could not build the hull: {err}") from err
    eq = h.equations
    keys = np.round(eq, 10)
    _, first = np.unique(keys, axis=0, return_index=True)
    eq = eq[np.sort(first)]
    return eq[:, :-1], -eq[:, -1], np.sort(h.vertices)
