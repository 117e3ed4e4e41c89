"""Vertex/facet conversion and variable elimination through pycddlib (the only `cdd` importer).

pycddlib-standalone 3.0 runs the double description method in floating point only (its
``cdd.gmp`` exact mode is not part of the standalone build). It is exact up to rounding on
well-conditioned input, but not on all input: it can stop with "numerical inconsistency", it
returns spurious rays (~1e-11) for bounded polytopes, and on sets with many nearly parallel
rows (a Minkowski sum hulled by Qhull, 100+ rows in 3-D) it silently loses vertices — about
one in eleven such 3-D pieces disagreed with Qhull, once 3 of 48 vertices came back. Every result
is therefore **validated** (DESIGN.md §3.9) before it is returned:

* H → V (:func:`h_to_v`): every point satisfies the inequalities; every ray ``r`` (lines both
  ways) satisfies ``A r̂ ≤ ε`` (a spurious ray of a bounded set violates some row by a lot);
  a bounded full-dimensional result holds every vertex — every edge of the polytope leaving a
  returned vertex ends at a returned vertex (:func:`_graph_closed`; the graph of a polytope is
  connected), so ``conv(points) ⊇ {A x ≤ b}``; a flat result needs the polyhedron flat (LPs
  across the points' affine hull) and every facet of ``conv(points)`` in that hull on a tight
  row; "empty" is confirmed by an LP.
* V → H (:func:`v_to_h`): every input point satisfies every row, every row is touched by a
  point, and every vertex of the rows is an input point (the same edge walk from the input
  points; every facet of the points' hull on a tight row when they are flat).
* Canonicalisation (:func:`canonical_h`): every kept row (equalities included) holds on the
  input's validated generators and every dropped row holds on those of the rows kept (points,
  rays and lines, so unbounded sets too); a row that fails is put back (a wrong equality
  dropped).
* Redundancy removal in :func:`stmpc.geometry.ops.remove_redundancy`: a dropped row that
  touches the polytope is checked by :func:`restore_needed_rows`.

``ε`` is ``EPS = 1e-9`` times the size of the set (:func:`_scale`).
A result that fails is recomputed with other row orders, then in exact rational arithmetic
(:mod:`stmpc.geometry.exact`, exact for the float input as given), so every answer is either
validated or exact. Hulls of points go through :mod:`stmpc.geometry.qhull_adapter`;
:func:`v_to_h` is kept for small inputs and cross-checks.

cdd's H-format is the array ``[b  −A]`` meaning ``b − A x ≥ 0`` (rows in ``lin_set`` are
equalities); its V-format is ``[t  v]`` with ``t = 1`` for a point and ``t = 0`` for a ray
(a line when in ``lin_set``).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import exact

_ORDERS = (None, "MAX_INDEX", "MIN_INDEX", "LEX_MAX", "MIN_CUTOFF")
EPS = 1e-9
"""Relative tolerance of the checks: a slack, or a distance to a row, is compared with
``EPS · max(1, ‖b‖∞, ‖points‖∞)`` on unit rows."""
_FLAT_ROW = 1e-7
"""A row whose part along the points' affine hull is shorter than this does not bound it."""

routes: Counter = Counter()
"""How many conversions each route answered: ``"float"`` (first cdd run valid), ``"reordered"``
(another row order), ``"exact"`` (rational arithmetic). Diagnostics and tests only."""


def _cdd():
    import cdd

    return cdd


def _run_cdd(array: list, generator: bool, order):
    cdd = _cdd()
    rep = cdd.RepType.GENERATOR if generator else cdd.RepType.INEQUALITY
    mat = cdd.matrix_from_array(array, rep_type=rep)
    row_order = None if order is None else getattr(cdd.RowOrderType, order)
    return cdd.polyhedron_from_matrix(mat, row_order=row_order)


def _validated(array: list, generator: bool, read, check, exact_route):
    """``read(poly)`` of the first cdd run (over the row orders) that passes ``check``; else
    ``exact_route()``. ``check(result)`` returns ``None`` when valid, else the reason."""
    for k, order in enumerate(_ORDERS):
        try:
            result = read(_run_cdd(array, generator, order))
        except RuntimeError:  # "Numerical inconsistency is found"
            continue
        if check(result) is None:
            routes["float" if k == 0 else "reordered"] += 1
            return result
    try:
        result = exact_route()
    except (ArithmeticError, ValueError, MemoryError) as err:
        raise SolverError(f"exact vertex/facet conversion failed: {err}") from err
    routes["exact"] += 1
    return result


def _h_array(A: np.ndarray, b: np.ndarray) -> list:
    return np.hstack([b.reshape(-1, 1), -A]).tolist()


def _unit(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows scaled to unit norm; zero rows kept as they are."""
    norms = np.linalg.norm(A, axis=1)
    norms[norms == 0] = 1.0
    return A / norms[:, None], b / norms


def _frame(V: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """``(x0, N)`` with ``aff(V) = {x0 + N z}`` (orthonormal ``N``, widths above ``eps``)."""
    x0 = V.mean(axis=0)
    if len(V) <= 1:
        return x0, np.zeros((V.shape[1], 0))
    _, _, Wt = np.linalg.svd(V - x0, full_matrices=False)
    proj = (V - x0) @ Wt.T
    return x0, Wt[(proj.max(axis=0) - proj.min(axis=0)) > eps].T


def _hull_simplices(Z: np.ndarray) -> np.ndarray | None:
    """Facet simplices ``(f, d)`` (point indices) of ``conv(Z)``, ``Z`` spanning ``R^d``;
    ``None`` when Qhull cannot build the hull."""
    d = Z.shape[1]
    if d == 1:
        return np.array([[int(np.argmax(Z[:, 0]))], [int(np.argmin(Z[:, 0]))]])
    from scipy.spatial import ConvexHull, QhullError

    try:
        return ConvexHull(Z).simplices
    except QhullError:
        try:
            return ConvexHull(Z, qhull_options="Qt Qbb Qc Q12").simplices
        except QhullError:
            return None


def _facets_on_rows(A: np.ndarray, b: np.ndarray, V: np.ndarray, eps: float) -> str | None:
    """Whether every facet of ``conv(V)`` (inside ``aff(V)``) lies on a row of ``A x ≤ b``
    tight at all its vertices, so that ``aff(V) ∩ {A x ≤ b} ⊆ conv(V)`` (``A`` unit rows;
    ``V ⊆ {A x ≤ b}`` checked by the caller). ``None`` when it holds, else the reason."""
    x0, N = _frame(V, eps)
    d = N.shape[1]
    if d == 0:
        return None
    simplices = _hull_simplices((V - x0) @ N)
    if simplices is None:
        return "Qhull could not build the hull of the points"
    tight = np.abs(V @ A.T - b) <= eps
    bounding = np.linalg.norm(A @ N, axis=1) > _FLAT_ROW
    on_row = np.all(tight[simplices], axis=1) & bounding[None, :]
    if not np.all(on_row.any(axis=1)):
        return f"{int((~on_row.any(axis=1)).sum())} hull facets lie on no row (vertices lost)"
    return None


#: Above this many ``(n − 1)``-subsets of a degenerate vertex's tight rows, its edge directions
#: come from the exact double description instead of :func:`_cone_edges`.
MAX_EDGE_SUBSETS = 4096


def _cone_edges(AT: np.ndarray) -> np.ndarray | None:
    """Unit edge directions of the pointed cone ``{e : A_T e ≤ 0}`` (``A_T`` unit rows of rank
    ``n``), or ``None`` when there are too many row subsets to try.

    Every extreme ray of a pointed cone in ``Rⁿ`` spans the null space of ``n − 1`` linearly
    independent tight rows, so trying every ``(n − 1)``-subset (null vector by SVD, both signs,
    kept when every row is ``≤ 10 EPS``) finds them all. Rounding can only add near-rays (the
    tolerance admits them), never drop a true one; an added direction that is no edge ends away
    from every known point and fails the check, sending the conversion to the next route.
    """
    from itertools import combinations
    from math import comb

    k, n = AT.shape
    if n == 1:
        return np.array([[1.0], [-1.0]])[np.all(np.array([[1.0], [-1.0]]) @ AT.T <= 10 * EPS,
                                                axis=1)]
    if comb(k, n - 1) > MAX_EDGE_SUBSETS:
        return None
    subsets = np.array(list(combinations(range(k), n - 1)))
    _, S, Vt = np.linalg.svd(AT[subsets], full_matrices=True)
    independent = S[:, -1] > 1e-9 * np.maximum(S[:, 0], 1e-300)
    E = Vt[independent, -1, :]
    E = np.vstack([E, -E])
    E = E[np.all(E @ AT.T <= 10 * EPS, axis=1)]
    if len(E) == 0:
        return E
    _, first = np.unique(np.round(E, 9), axis=0, return_index=True)
    return E[np.sort(first)]


def _graph_closed(A: np.ndarray, b: np.ndarray, V: np.ndarray, eps: float) -> str | None:
    """Whether every edge of ``{A x ≤ b}`` leaving a point of ``V`` ends at a point of ``V``
    (``A`` unit rows, ``V`` inside). The graph of a polytope is connected, so then ``V`` holds
    every vertex: ``conv(V) ⊇ {A x ≤ b}``. ``None`` when it holds, else the reason.

    At a vertex ``v`` with tight rows ``T`` the edge directions are the extreme rays of the cone
    ``{e : A_T e ≤ 0}`` (``−A_T⁻¹`` for a simple vertex, all simple vertices in one batch; exact
    double description for a degenerate one); each edge is followed to the first row it meets
    (ratio test) and its end must lie within ``100 ε`` of a point of ``V``. Points of ``V`` with
    fewer than ``n`` independent tight rows are not vertices and are skipped.
    """
    n = A.shape[1]
    slack = b - V @ A.T
    room = np.maximum(slack, 0.0)
    tight = slack <= eps
    count = tight.sum(axis=1)
    ends = []
    seen = 0  # points confirmed to be vertices
    simple = np.flatnonzero(count == n)
    if len(simple):  # batched: -A_T⁻¹ for every simple vertex at once
        T = np.argsort(~tight[simple], axis=1, kind="stable")[:, :n]
        AT = A[T]
        ok = np.linalg.cond(AT) < 1e8
        E = -np.transpose(np.linalg.inv(np.where(ok[:, None, None], AT, np.eye(n))), (0, 2, 1))
        E = E[ok] / np.linalg.norm(E[ok], axis=2, keepdims=True)
        rows, T = simple[ok], T[ok]
        rate = E @ A.T
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where((rate > 1e-12) & ~tight[rows][:, None, :],
                         room[rows][:, None, :] / rate, np.inf)
        hit = t.argmin(axis=2)
        step = np.take_along_axis(t, hit[..., None], axis=2)[..., 0]
        if np.any(~np.isfinite(step)):
            return "an edge of a bounded result is unbounded"
        # an end whose tight rows (T minus the row left, plus the row hit) are those of a known
        # point is found; the others are matched by distance
        pattern = np.repeat(tight[rows][:, None, :], n, axis=1)
        k_idx, e_idx = np.meshgrid(np.arange(len(rows)), np.arange(n), indexing="ij")
        pattern[k_idx, e_idx, T] = False
        pattern[k_idx, e_idx, hit] = True
        known = {row.tobytes() for row in np.packbits(tight, axis=1)}
        packed = np.packbits(pattern.reshape(-1, len(b)), axis=1)
        found = np.array([row.tobytes() in known for row in packed], dtype=bool)
        X = (V[rows][:, None, :] + step[..., None] * E).reshape(-1, n)
        ends.append(X[~found])
        count[rows] = -1  # done
        seen += len(rows)
    for k in np.flatnonzero(count >= n):  # degenerate (or ill-conditioned) vertices
        AT = A[tight[k]]
        if np.linalg.matrix_rank(AT, tol=1e-9) < n:
            continue
        E = _cone_edges(AT)
        if E is None:
            rays, lines = exact.extreme_rays(exact._integer_rows(-AT))
            if lines:
                continue
            E = np.array([[float(x) for x in r] for r in rays], dtype=float).reshape(-1, n)
            E = E / np.linalg.norm(E, axis=1, keepdims=True)
        seen += 1
        rate = E @ A.T
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where((rate > 1e-12) & ~tight[k][None, :], room[k][None, :] / rate, np.inf)
        step = t.min(axis=1)
        if np.any(~np.isfinite(step)):
            return "an edge of a bounded result is unbounded"
        ends.append(V[k] + step[:, None] * E)
    if seen == 0:
        return "no point of the result is a vertex"
    X = np.vstack(ends) if ends else np.zeros((0, n))
    reach = 100 * eps  # an edge ending this close to a known point counts as found
    if len(X) * len(V) <= 200_000:
        dist = np.abs(X[:, None, :] - V[None, :, :]).max(axis=2).min(axis=1)
    else:
        from scipy.spatial import cKDTree

        dist, _ = cKDTree(V).query(X, p=np.inf)
    if np.any(dist > reach):
        return f"{int((dist > reach).sum())} edges end at no point of the result (vertices lost)"
    return None


def _flat_as_claimed(A: np.ndarray, b: np.ndarray, V: np.ndarray, eps: float) -> str | None:
    """For points spanning less than ``Rⁿ``: whether ``{A x ≤ b}`` lies in their affine hull
    (``2 (n − d)`` LPs across it)."""
    from stmpc.geometry.lp import maximize_many

    x0, N = _frame(V, eps)
    n, d = N.shape
    if d == n:
        return None
    if d == 0:
        C = np.eye(n)
    else:
        U, _, _ = np.linalg.svd(N, full_matrices=True)
        C = U[:, d:].T
    values, statuses = maximize_many(A, b, np.vstack([C, -C]))
    if "error" in statuses:
        return "LP failed while checking flatness"
    ref = np.concatenate([C @ x0, -(C @ x0)])
    if np.any(values > ref + eps):
        return "the polyhedron is wider than the points' affine hull (a dimension lost)"
    return None


def _scale(b: np.ndarray, *arrays: np.ndarray) -> float:
    """``EPS`` times the size of the set: the largest coordinate of the points given, else the
    median offset of the unit rows ``b`` (far redundant rows, e.g. nearly zero rows of an
    elimination normalised to offsets of 1e16, must not loosen the checks)."""
    top = 0.0
    for X in arrays:
        top = max(top, float(np.abs(X).max(initial=0.0)))
    if not any(np.size(X) for X in arrays) and np.size(b):
        top = float(np.median(np.abs(b)))
    return EPS * max(1.0, top)


def check_generators(A: np.ndarray, b: np.ndarray, points: np.ndarray, rays: np.ndarray,
                     lines: np.ndarray) -> str | None:
    """``None`` when ``conv(points) + cone(rays) + span(lines) = {x : A x ≤ b}`` passes the
    checks of the module docstring, else the reason it fails.

    Points must satisfy every row, rays and lines must be recession directions; a bounded
    result must cover the polyhedron (every facet of its hull on a tight row, and flat only if
    the polyhedron is); no generator at all must be confirmed empty by an LP.
    """
    A, b = _unit(np.asarray(A, dtype=float), np.asarray(b, dtype=float).reshape(-1))
    eps = _scale(b, points)
    if len(points) == 0:
        if len(rays) or len(lines):
            return "rays without a point"
        from stmpc.geometry.lp import solve_lp

        n = A.shape[1]
        depth = solve_lp(np.r_[np.zeros(n), -1.0], np.hstack([A, np.ones((len(A), 1))]), b,
                         bounds=[(None, None)] * n + [(None, 1.0)])
        if depth.status == "error":
            return "LP failed while checking emptiness"
        if depth.status == "optimal" and -depth.value >= -eps:
            return "reported empty but the inequalities have a solution"
        return None
    if np.any(points @ A.T > b + eps):
        return "a point violates the inequalities"
    for D, both in ((rays, False), (lines, True)):
        if len(D):
            Dn = D / np.linalg.norm(D, axis=1, keepdims=True)
            S = Dn @ A.T
            if np.any(S > EPS * 10) or (both and np.any(S < -EPS * 10)):
                return "a spurious ray or line (not a recession direction)"
    if len(rays) or len(lines):
        return None
    reason = _flat_as_claimed(A, b, points, eps)
    if reason is None and _frame(points, eps)[1].shape[1] == A.shape[1]:
        reason = _graph_closed(A, b, points, eps)
    elif reason is None:
        reason = _facets_on_rows(A, b, points, eps)
    return reason


def check_facets(points: np.ndarray, A: np.ndarray, b: np.ndarray) -> str | None:
    """``None`` when ``{x : A x ≤ b} = conv(points)`` passes the checks of the module
    docstring (points satisfy every row, every row touched, every hull facet on a tight row,
    and the rows flat where the points are), else the reason it fails."""
    V = np.asarray(points, dtype=float)
    if len(A) == 0:
        return "no row for a bounded hull"
    A, b = _unit(np.asarray(A, dtype=float), np.asarray(b, dtype=float).reshape(-1))
    eps = _scale(b, V)
    slack = V @ A.T - b
    if np.any(slack > eps):
        return "an input point violates a row"
    if not np.all((slack >= -eps).any(axis=0)):
        return "a row touches no input point"
    reason = _flat_as_claimed(A, b, V, eps)
    if reason is None and _frame(V, eps)[1].shape[1] == A.shape[1]:
        reason = _graph_closed(A, b, V, eps)  # every vertex of the rows is an input point
    elif reason is None:
        reason = _facets_on_rows(A, b, V, eps)
    return reason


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
    rays or lines, an empty one has no generator at all. Points include every vertex (a
    float result may also hold a few non-extreme boundary points; an exact one is minimal).
    Validated (:func:`check_generators`), else recomputed exactly (:mod:`.exact`).
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    n = A.shape[1]
    if A.shape[0] == 0:
        eye = np.eye(n)
        return np.zeros((1, n)), np.zeros((0, n)), eye

    def read(poly):
        gen = _cdd().copy_generators(poly)
        if not gen.array:
            return np.zeros((0, n)), np.zeros((0, n)), np.zeros((0, n))
        G = np.array(gen.array, dtype=float)
        lin = np.zeros(len(G), dtype=bool)
        if gen.lin_set:
            lin[list(gen.lin_set)] = True
        point = G[:, 0] > 0.5
        return G[point & ~lin, 1:], G[~point & ~lin, 1:], G[~point & lin, 1:]

    return _validated(_h_array(A, b), False, read, lambda res: check_generators(A, b, *res),
                      lambda: exact.h_to_v(A, b))


def v_to_h(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)`` with ``conv(points) = {x : A x ≤ b}``; ``points`` has shape ``(k, n)``, ``k ≥ 1``.

    A lower-dimensional hull (a point, a segment, …) comes back with its affine hull as pairs
    of opposite inequalities. Rows are not normalised. Validated (:func:`check_facets`), else
    recomputed exactly (:mod:`.exact`).
    """
    V = np.asarray(points, dtype=float)
    k, n = V.shape
    if k == 0:
        raise ValueError("v_to_h needs at least one point")

    def read(poly):
        ineq = _cdd().copy_inequalities(poly)
        return _split_h(ineq.array, ineq.lin_set, n)

    return _validated(np.hstack([np.ones((k, 1)), V]).tolist(), True, read,
                      lambda res: check_facets(V, *res), lambda: exact.v_to_h(V))


def _violated(gens: tuple[np.ndarray, np.ndarray, np.ndarray], A: np.ndarray, b: np.ndarray,
              eps: float) -> np.ndarray:
    """Which unit rows ``a·x ≤ β`` fail somewhere on ``conv(points) + cone(rays) + span(lines)``:
    at a point by more than ``eps``, along a ray or a line by more than ``10 EPS``."""
    pts, rays, lines = gens
    bad = np.zeros(len(A), dtype=bool)
    if len(pts):
        bad |= (pts @ A.T - b).max(axis=0) > eps
    for D, both in ((rays, False), (lines, True)):
        if len(D):
            S = (D / np.linalg.norm(D, axis=1, keepdims=True)) @ A.T
            bad |= S.max(axis=0) > 10 * EPS
            if both:
                bad |= S.min(axis=0) < -10 * EPS
    return bad


def _repair_canonical(A: np.ndarray, b: np.ndarray, A2: np.ndarray, b2: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """``(A2, b2)`` checked against the input ``(A, b)`` and repaired.

    A kept row that does not hold on the input's validated generators (a wrong implicit
    equality) is dropped; an input row that does not hold on the generators of the rows kept
    is added back, until none is left. Then ``{A2 x ≤ b2} = {A x ≤ b}`` up to ``EPS`` (bounded
    or not), at the cost of minimality where a repair was needed. (An LP check would be only as
    precise as HiGHS' feasibility tolerance, ~1e-7.)
    """
    if len(A2) == 0:
        return A, b
    Au, bu = _unit(A, b)
    gens = h_to_v(A, b)
    eps = _scale(bu, gens[0])
    if len(gens[0]) == 0:  # the input is empty: the result must be too
        return (A2, b2) if len(h_to_v(A2, b2)[0]) == 0 else (A, b)
    A2u, b2u = _unit(A2, b2)
    keep = ~_violated(gens, A2u, b2u, eps)
    if not keep.all():
        routes["repaired"] += 1
    A2, b2 = A2[keep], b2[keep]
    for _ in range(len(A)):
        if len(A2) == 0:
            return A, b
        missing = _violated(h_to_v(A2, b2), Au, bu, eps)
        if not missing.any():
            return A2, b2
        routes["repaired"] += 1
        A2, b2 = np.vstack([A2, A[missing]]), np.concatenate([b2, b[missing]])
    return A, b


def restore_needed_rows(A: np.ndarray, b: np.ndarray, keep: np.ndarray, suspects: np.ndarray
                        ) -> np.ndarray:
    """``keep`` with every row of ``suspects`` put back that the kept rows do not imply.

    For a redundancy test that dropped rows it could not classify with certainty (rows touching
    the polytope at fewer than ``n`` independent vertices, e.g. a facet between nearly parallel
    rows): the validated vertices of ``{A_keep x ≤ b_keep}`` must satisfy every suspect row,
    else the most violated one is kept and the test repeated. ``A`` has unit rows, the kept
    set must be bounded (otherwise every suspect is kept).
    """
    keep = np.asarray(keep, dtype=bool).copy()
    todo = np.flatnonzero(np.asarray(suspects, dtype=bool) & ~keep)
    while len(todo):
        pts, rays, lines = h_to_v(A[keep], b[keep])
        if len(rays) or len(lines):
            keep[todo] = True
            break
        if len(pts) == 0:
            break
        worst = (pts @ A[todo].T - b[todo]).max(axis=0)
        eps = _scale(b, pts)
        if worst.max() <= eps:
            break
        routes["row restored"] += 1
        keep[todo[int(np.argmax(worst))]] = True
        todo = np.delete(todo, int(np.argmax(worst)))
    return keep


def canonical_h(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimal H-representation of ``{x : A x ≤ b}`` (cdd ``matrix_canonicalize``).

    Redundant rows are removed and implicit equalities found; equalities are returned as pairs
    of inequalities. Works for unbounded polyhedra too. An empty polyhedron may come back with
    a row ``0·x ≤ b``, ``b < 0``. Checked by LPs against the input (:func:`_repair_canonical`):
    a row wrongly dropped is put back, so the set is always the input's.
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
    A2, b2 = _split_h(mat.array, mat.lin_set, n)
    return _repair_canonical(A, b, A2, b2)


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
