"""Exact operations on H-polytopes ``P = {x ∈ Rⁿ : A x ≤ b}`` in any dimension (DESIGN.md §3.1).

Every function is pure and exact up to floating-point rounding and the stated tolerance: no
operation here approximates a set (the sound approximations with a size knob live in
:mod:`stmpc.geometry.approx`). LPs go through :mod:`stmpc.geometry.lp` (HiGHS), vertex
enumeration and variable elimination through :mod:`stmpc.geometry.cdd_adapter` (pycddlib),
hulls of point sets through :mod:`stmpc.geometry.qhull_adapter` (Qhull), and planar sets with
known vertices take the closed forms of :mod:`stmpc.geometry.planar`.

At scale (``docs/DESIGN.md``, "Set representation at scale"): vertex enumeration is used only
where it is cheap. Above :data:`REDUNDANCY_VERTEX_DIM` dimensions redundancy is removed by
Clarkson's LP algorithm (:mod:`stmpc.geometry.redundancy`); polytopes, dynamics and ``U``
that split into coordinate blocks (stacked double integrators) are reduced and pre-imaged
block by block (:mod:`stmpc.geometry.product`), so an ``n``-state product of planar systems
costs ``n/2`` planar computations instead of one with ``∏`` vertices; overlaps are decided from
cached vertices before a Chebyshev LP (:func:`overlap_certificate`).

Conventions

* ``tol`` is a distance: rows are scaled to unit norm before a slack is compared with it, so
  ``x ∈ P`` up to ``tol`` means ``A_i x ≤ b_i + tol ‖A_i‖`` for every row.
* Closed forms are used where they exist (boxes: ``h(d) = d·c + |d|·r``; a cached vertex set:
  ``h(d) = max_v d·v``); LPs only where nothing cheaper is exact.
* ``HPolytope.vertices`` (optional V-representation, see :class:`HPolytope`) is used when
  present and attached to results when it comes for free (boxes, affine maps, sums, hulls,
  clips, projections by vertices, redundancy removal). Use :func:`with_vertices` to compute it
  once for a set that is queried often (feasible-set members, the disturbance set ``W``).
* An LP or cdd failure raises :class:`~stmpc.errors.SolverError`; nothing reads a failure as
  "empty" or "contained". Each predicate documents the safe reading for callers that must
  continue after such an error.
* Sets that must be bounded (vertex enumeration, non-invertible affine maps, Minkowski sums)
  raise ``ValueError`` when they are not.
"""

from __future__ import annotations

import numpy as np

from stmpc.errors import SolverError
from stmpc.geometry import cdd_adapter, planar, product, qhull_adapter, redundancy
from stmpc.geometry.lp import maximize_many, solve_lp
from stmpc.geometry.polytope import HPolytope

TOL = 1e-9
_ZERO_ROW = 1e-12
VERTEX_DIM = 3
"""Up to this dimension one cdd vertex enumeration is cheaper than a handful of LPs."""


# ---------------------------------------------------------------------------------------------
# small helpers


def unit_rows(P: HPolytope, tol: float = TOL) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(A, b, trivially_empty)``: rows scaled to ``‖A_i‖ = 1``, zero rows dropped.

    ``trivially_empty`` is true when a zero row reads ``0 ≤ b_i`` with ``b_i < −tol``.
    """
    A, b = P.A, P.b
    norms = np.sqrt(np.einsum("ij,ij->i", A, A))
    zero = norms <= _ZERO_ROW
    if zero.any():
        if np.any(b[zero] < -tol):
            return A[:0], b[:0], True
        A, b, norms = A[~zero], b[~zero], norms[~zero]
    return A / norms[:, None], b / norms, False


def _dedupe_points(V: np.ndarray, tol: float) -> np.ndarray:
    """``V`` without repeated points (within ``tol``, ∞-norm; large sets by rounding)."""
    if len(V) > 64:  # grid rounding: near-equal points may survive, which is harmless
        _, first = np.unique(np.round(V / max(tol, 1e-12)), axis=0, return_index=True)
        return V[np.sort(first)]
    return planar.dedupe_points(V, tol)


def box_bounds(P: HPolytope) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` when every row of ``P`` bounds a single coordinate, else ``None``.

    Detects boxes written in any row order and scaling (``HPolytope.box`` and others). An
    unbounded coordinate gives ``None``; ``lower > upper`` somewhere means ``P`` is empty.
    """
    A = P.A
    m, n = A.shape
    if m < 2 * n:
        return None
    nz = A != 0.0
    if not np.all(nz.sum(axis=1) == 1):
        return None
    col = np.argmax(nz, axis=1)
    val = A[np.arange(m), col]
    bound = P.b / val
    upper = np.full(n, np.inf)
    lower = np.full(n, -np.inf)
    pos = val > 0
    np.minimum.at(upper, col[pos], bound[pos])
    np.maximum.at(lower, col[~pos], bound[~pos])
    if not (np.all(np.isfinite(upper)) and np.all(np.isfinite(lower))):
        return None
    return lower, upper


def affine_frame(V: np.ndarray, tol: float = TOL) -> tuple[np.ndarray, np.ndarray]:
    """``(x0, N)`` with ``aff(V) = {x0 + N z}``; ``N`` has orthonormal columns, shape ``(n, d)``.

    ``d`` counts the principal directions along which the points spread by more than ``tol``.
    """
    x0 = V.mean(axis=0)
    C = V - x0
    if len(V) <= 1:
        return x0, np.zeros((V.shape[1], 0))
    if len(V) > 8 * V.shape[1]:  # many points: principal axes from the n×n scatter matrix
        _, vecs = np.linalg.eigh(C.T @ C)
        Wt = vecs[:, ::-1].T
    else:
        _, _, Wt = np.linalg.svd(C, full_matrices=False)
    proj = C @ Wt.T
    widths = proj.max(axis=0) - proj.min(axis=0)
    return x0, Wt[widths > tol].T


def spans_space(V: np.ndarray, n: int, tol: float = TOL) -> bool:
    """Whether the points ``V`` ``(k, n)`` spread by more than ``tol`` along ``n`` principal
    directions (:func:`affine_frame`): their hull has interior in ``R^n``."""
    return len(V) > n and affine_frame(V, tol)[1].shape[1] == n


# ---------------------------------------------------------------------------------------------
# LP-based queries


def chebyshev_ball(P: HPolytope, tol: float = TOL) -> tuple[np.ndarray, float]:
    """Centre and radius of the largest ball in ``P``: ``max r  s.t.  A_i x + r‖A_i‖ ≤ b_i``.

    One LP in ``n + 1`` variables with ``r`` free, so the optimum is the signed depth of the
    deepest point. The radius is ``−inf`` when ``P`` is empty (depth below ``−tol``; the centre
    is then the least-violating point), ``0`` for a nonempty set without interior and ``+inf``
    when ``P`` contains arbitrarily large balls (the centre is then inside a unit ball in
    ``P``). Raises :class:`SolverError` if the LP fails.
    """
    n = P.dim
    A, b, empty = unit_rows(P, tol)
    if empty:
        return np.full(n, np.nan), -np.inf
    if A.shape[0] == 0:
        return np.zeros(n), np.inf
    c = np.zeros(n + 1)
    c[-1] = -1.0
    G = np.hstack([A, np.ones((A.shape[0], 1))])
    res = solve_lp(c, G, b)
    if res.status == "unbounded":
        capped = solve_lp(c, G, b, bounds=[(None, None)] * n + [(None, 1.0)])
        if capped.status != "optimal":
            raise SolverError(f"Chebyshev LP (capped) ended with status {capped.status!r}")
        return capped.x[:n], np.inf
    if res.status != "optimal":
        raise SolverError(f"Chebyshev LP ended with status {res.status!r}")
    radius = float(res.x[-1])
    if radius < -tol:
        return res.x[:n], -np.inf
    return res.x[:n], max(radius, 0.0)


def is_empty(P: HPolytope, tol: float = TOL) -> bool:
    """Whether no ``x`` satisfies ``A_i x ≤ b_i + tol‖A_i‖`` (Chebyshev depth below ``−tol``).

    Uses the cached vertices when present (empty iff none). On :class:`SolverError` a belief
    (outer approximation) must keep the piece (read "not empty"); a feasible set (inner
    approximation) must drop it (read "empty").
    """
    if P.vertices is not None:
        return len(P.vertices) == 0
    return chebyshev_ball(P, tol)[1] == -np.inf


def has_interior(P: HPolytope, tol: float = TOL) -> bool:
    """Whether ``P`` is full-dimensional, beyond the tolerance ``tol``.

    Without cached vertices: the Chebyshev radius exceeds ``tol`` (one LP). With cached
    vertices, no LP: they must spread by more than ``tol`` along every principal direction
    (in the plane: some triangle of them is wider than ``tol``). The two criteria agree up to
    a factor of order ``n`` in the threshold. On :class:`SolverError`, read "has interior"
    when an overlap would make something unsafe (determinacy), "no interior" only where
    dropping the set errs on the safe side.
    """
    if P.vertices is not None:
        if len(P.vertices) <= P.dim:
            return False
        if P.dim == 2:
            return planar.is_full(P.vertices, tol)
        return affine_frame(P.vertices, tol)[1].shape[1] == P.dim
    return chebyshev_ball(P, tol)[1] > tol


def overlap_certificate(P: HPolytope, Q: HPolytope, tol: float = TOL) -> bool | None:
    """Whether ``P ∩ Q`` has interior, decided without an LP from cached vertices, or ``None``.

    ``False`` when a row of one operand has every vertex of the other on its far side (within
    ``tol``): the intersection then lies in a slab of width ``tol``. ``True`` when a vertex of a
    full-dimensional operand (cached vertices, more than ``n``, spanning ``Rⁿ``) lies in the
    interior of the other by more than ``tol``: every neighbourhood of a vertex of a
    full-dimensional polytope holds interior points of it, so a small ball lies in both.
    ``None`` (undecided: use an LP) otherwise.
    """
    for X, Y in ((P, Q), (Q, P)):
        V = X.vertices
        if V is None or len(V) == 0 or Y.n_constraints == 0:
            continue
        A, b, empty = unit_rows(Y, tol)
        if empty:
            return False
        slack = V @ A.T - b
        if np.any(slack.min(axis=0) >= -tol):
            return False
        if np.any(slack.max(axis=1) < -tol) and spans_space(V, X.dim, tol):
            return True
    return None


def contains_point(P: HPolytope, x: np.ndarray, tol: float = TOL) -> np.ndarray | bool:
    """Whether ``A_i x ≤ b_i + tol‖A_i‖`` for all rows; ``x`` is ``(n,)`` or ``(k, n)``."""
    A, b, empty = unit_rows(P, tol)
    x = np.asarray(x, dtype=float)
    if empty:
        return np.zeros(x.shape[:-1], dtype=bool) if x.ndim > 1 else False
    if A.shape[0] == 0:
        return np.ones(x.shape[:-1], dtype=bool) if x.ndim > 1 else True
    inside = np.all(x @ A.T <= b + tol, axis=-1)
    return inside if x.ndim > 1 else bool(inside)


def _try_vertices(P: HPolytope, tol: float) -> np.ndarray | None:
    """Vertices of ``P`` (cached or by cdd), or ``None`` when ``P`` is unbounded."""
    try:
        return vertices(P, tol)
    except ValueError:
        return None


def support(P: HPolytope, directions: np.ndarray, tol: float = TOL) -> np.ndarray:
    """Support function ``h_P(d) = max_{x∈P} d·x`` for the rows of ``directions`` ``(k, n)``.

    Returns shape ``(k,)``: ``−inf`` everywhere for an empty ``P``, ``+inf`` where ``P`` is
    unbounded. Cached vertices or a box give closed forms; in dimension ≤ 3 the vertices are
    enumerated once (cdd) for two or more directions; otherwise one warm-started LP each.
    """
    D = np.atleast_2d(np.asarray(directions, dtype=float))
    if P.vertices is not None:
        if len(P.vertices) == 0:
            return np.full(len(D), -np.inf)
        return (P.vertices @ D.T).max(axis=0)
    box = box_bounds(P)
    if box is not None:
        lower, upper = box
        if np.any(lower > upper):
            return np.full(len(D), -np.inf)
        return D @ ((lower + upper) / 2) + np.abs(D) @ ((upper - lower) / 2)
    if P.dim <= VERTEX_DIM and len(D) >= 2:
        V = _try_vertices(P, tol)
        if V is not None:
            return (V @ D.T).max(axis=0) if len(V) else np.full(len(D), -np.inf)
    values, statuses = maximize_many(P.A, P.b, D)
    if "error" in statuses:
        raise SolverError("support LP failed")
    return values


def bounding_box(P: HPolytope, tol: float = TOL) -> tuple[np.ndarray, np.ndarray]:
    """Tightest box ``[lower, upper]`` around ``P`` from ``h_P(±e_i)`` (2n LPs at most).

    An empty ``P`` gives ``lower = +inf``, ``upper = −inf``.
    """
    n = P.dim
    eye = np.eye(n)
    h = support(P, np.vstack([eye, -eye]), tol)
    return -h[n:], h[:n]


def is_subset(inner: HPolytope, outer: HPolytope, tol: float = TOL, dense: bool = False
              ) -> bool:
    """``inner ⊆ outer``: ``max_{x ∈ inner} a_i·x ≤ b_i + tol`` for every unit row of ``outer``.

    Exact. The empty set is a subset of everything. With vertices of ``inner`` (cached, or
    enumerated in dimension ≤ 3) it is one matrix product; otherwise one LP per row of
    ``outer``, stopping at the first row an optimum exceeds (a witness: "not a subset", even if
    a later LP would have failed), skipping the rows ``inner`` has itself (same unit normal,
    offset no larger: they hold on ``inner``). On :class:`SolverError` a safety check must read
    "not a subset". ``dense=True`` solves the LPs by DAQP first
    (:func:`stmpc.geometry.dense_lp.maximize_dense`, to ~1e-9; HiGHS when a solve fails): only
    for decisions whose error costs quality, not soundness (pruning an inner union).
    """
    Ao, bo, outer_empty = unit_rows(outer, tol)
    V = inner.vertices
    if V is None and inner.dim <= VERTEX_DIM:
        V = _try_vertices(inner, tol)
    if V is not None:
        if len(V) == 0:
            return True
        if outer_empty:
            return False
        return bool(np.all(V @ Ao.T <= bo + tol))
    if outer_empty:
        return is_empty(inner, tol)
    if Ao.shape[0] == 0:
        return True
    Ai, bi, inner_empty = unit_rows(inner, tol)
    if inner_empty:
        return True
    # a row of ``outer`` that ``inner`` has too (same unit normal, offset no larger) holds on
    # ``inner`` without an LP (its support there is at most that offset)
    if Ai.shape[0]:
        same = np.all(Ao[:, None, :] == Ai[None, :, :], axis=2)  # bit-identical normals
        held = np.any(same & (bi[None, :] <= bo[:, None] + tol), axis=1)
        Ao, bo = Ao[~held], bo[~held]
        if Ao.shape[0] == 0:
            return True
    if dense:
        from stmpc.geometry.dense_lp import maximize_dense

        values, _, ok = maximize_dense(inner.A, inner.b, Ao, stop_above=bo + tol)
        if np.any(ok & (values > bo + tol)):
            return False
        if ok.all():
            return True
    values, statuses = maximize_many(inner.A, inner.b, Ao, stop_above=bo + tol)
    if "skipped" in statuses or np.any(values > bo + tol):
        return False  # a row of ``outer`` is exceeded (an optimum, so a true witness)
    if "error" in statuses:
        raise SolverError("subset LP failed")
    return True


# ---------------------------------------------------------------------------------------------
# representation changes


def vertices(P: HPolytope, tol: float = TOL) -> np.ndarray:
    """The vertices of the bounded polytope ``P``, shape ``(k, n)`` (``k = 0`` if empty).

    Cached vertices are returned as they are, a box gives its corners; otherwise cdd enumerates
    them (lower-dimensional polytopes included: a point gives one vertex, a segment two).
    Raises ``ValueError`` for an unbounded ``P``.
    """
    if P.vertices is not None:
        return P.vertices
    n = P.dim
    if n <= 8:
        box = box_bounds(P)
        if box is not None:
            lower, upper = box
            if np.any(lower > upper):
                return np.zeros((0, n))
            corners = np.array(np.meshgrid(*zip(lower, upper, strict=True), indexing="ij"))
            return _dedupe_points(corners.reshape(n, -1).T, tol)
    A, b, empty = unit_rows(P, tol)
    if empty:
        return np.zeros((0, n))
    if A.shape[0] == 0:
        raise ValueError("vertices: the polyhedron is unbounded (no constraint)")
    points, rays, lines = cdd_adapter.h_to_v(A, b)
    if len(rays) or len(lines):
        raise ValueError("vertices: the polyhedron is unbounded")
    return _dedupe_points(points, tol)


def with_vertices(P: HPolytope, tol: float = TOL) -> HPolytope:
    """``P`` with its vertex set attached (same H-representation)."""
    if P.vertices is not None:
        return P
    return HPolytope(P.A, P.b, vertices=vertices(P, tol))


def _complement(N: np.ndarray) -> np.ndarray:
    """Orthonormal basis ``(n, n − d)`` of the orthogonal complement of ``N``'s columns."""
    n, d = N.shape
    if d == 0:
        return np.eye(n)
    U, _, _ = np.linalg.svd(N, full_matrices=True)
    return U[:, d:]


def from_vertices(V: np.ndarray, tol: float = TOL) -> HPolytope:
    """The convex hull of the points ``V`` ``(k, n)`` as an H-polytope with its vertices cached.

    Exact: the points are expressed in their affine hull ``x0 + N z`` (``d`` dimensions), the
    hull is taken there (an interval for ``d = 1``, Qhull for ``d ≥ 2``) and lifted back; a
    lower-dimensional hull keeps its affine hull as pairs of opposite inequalities (a point
    ``p`` gives ``x ≤ p``, ``−x ≤ −p``). ``k = 0`` gives the empty set. Points of ``V`` that are
    not extreme are dropped from the cache.
    """
    V = np.atleast_2d(np.asarray(V, dtype=float))
    n = V.shape[1]
    if V.shape[0] == 0:
        return HPolytope.empty(n)
    V = _dedupe_points(V, tol)
    x0, N = affine_frame(V, tol)
    d = N.shape[1]
    if d == 0:
        eye = np.eye(n)
        return HPolytope(np.vstack([eye, -eye]), np.concatenate([x0, -x0]), vertices=x0[None])
    Z = (V - x0) @ N
    if d == 1:
        Az, bz = np.array([[1.0], [-1.0]]), np.array([Z.max(), -Z.min()])
        extreme = np.array([int(np.argmax(Z)), int(np.argmin(Z))])
    else:
        try:
            Az, bz, extreme = qhull_adapter.hull(Z)
        except SolverError:  # Qhull gave up on a nearly degenerate set: cdd, then its vertices
            Az, bz = cdd_adapter.v_to_h(Z)
            Az, bz, _ = unit_rows(HPolytope(Az, bz), tol)
            extreme = np.flatnonzero((np.abs(Z @ Az.T - bz) <= max(tol, 1e-9)).sum(axis=1) >= d)
    A = Az @ N.T
    b = bz + A @ x0
    if d < n:
        C = _complement(N).T
        A = np.vstack([A, C, -C])
        b = np.concatenate([b, C @ x0, -(C @ x0)])
    return HPolytope(A, b, vertices=V[extreme])


REDUNDANCY_VERTEX_DIM = 4
"""Up to this dimension :func:`remove_redundancy` enumerates vertices (cdd) by default; above,
it runs Clarkson's LP algorithm (:mod:`stmpc.geometry.redundancy`). Measured in
``docs/DESIGN.md`` ("Set representation at scale")."""


def remove_redundancy(P: HPolytope, tol: float = TOL, method: str = "auto",
                      ball: tuple[np.ndarray, float] | None = None) -> HPolytope:
    """An equivalent H-representation with unit rows and no redundant row.

    Zero rows are dropped (or make the result :meth:`HPolytope.empty`), rows are normalised and
    equal normals merged. ``method``:

    * ``"vertices"``: for a bounded ``P`` the facets are the rows active at ``≥ n`` affinely
      independent vertices (vertices by cdd, attached to the result); a lower-dimensional ``P``
      is rebuilt from its vertices (its affine hull as pairs of opposite rows); an unbounded
      ``P`` goes through cdd's canonicalisation.
    * ``"lp"``: Clarkson's algorithm (:func:`stmpc.geometry.redundancy.nonredundant_rows`),
      ``m + #facets`` small LPs, no vertex enumeration; a ``P`` without interior keeps its
      (normalised) rows, an empty one gives :meth:`HPolytope.empty`. No vertices attached.
    * ``"auto"`` (default): ``"vertices"`` when ``P`` carries its vertices or ``n ≤``
      :data:`REDUNDANCY_VERTEX_DIM`, else ``"lp"``. A product of polytopes in coordinate
      blocks (every row in one block, :func:`stmpc.geometry.product.row_blocks`) is reduced
      block by block, each in its own dimension.

    ``ball``: ``P``'s Chebyshev ball ``(centre, radius)`` (:func:`chebyshev_ball`) when the
    caller has it already; the LP route then skips that LP (merging equal normals keeps the
    set, so the ball stays valid).
    """
    n = P.dim
    A, b, empty = unit_rows(P, tol)
    if empty:
        return HPolytope.empty(n)
    if A.shape[0] == 0:
        return HPolytope(A, b)
    # merge only rows whose unit normals agree to rounding: merging normals 1e-6 apart (as
    # planar.dedupe_normals does) moves the set by 1e-6 times its diameter
    _, first, group = np.unique(np.round(A, 14), axis=0, return_index=True, return_inverse=True)
    tightest = np.full(len(first), np.inf)
    np.minimum.at(tightest, group.reshape(-1), b)
    A, b = A[first], tightest
    if method == "auto" and P.vertices is None and n > 2:
        blocks = product.row_blocks(A)
        if len(blocks) > 1:
            return product.reduce_blocks(A, b, blocks, lambda Q: remove_redundancy(Q, tol))
    if method == "lp" or (method == "auto" and P.vertices is None and n > REDUNDANCY_VERTEX_DIM):
        return _redundancy_by_lp(A, b, tol, ball)
    V = P.vertices
    if V is None:
        points, rays, lines = cdd_adapter.h_to_v(A, b)
        if len(rays) or len(lines):
            try:
                A2, b2 = cdd_adapter.canonical_h(A, b)
            except SolverError:  # cdd's LPs cycled: Clarkson's algorithm on HiGHS instead
                return _redundancy_by_lp(A, b, tol)
            A2, b2, empty = unit_rows(HPolytope(A2, b2), tol)
            return HPolytope.empty(n) if empty else HPolytope(A2, b2)
        V = _dedupe_points(points, tol)
    if len(V) == 0:
        return HPolytope.empty(n)
    if affine_frame(V, tol)[1].shape[1] < n:
        return from_vertices(V, tol)
    active = np.abs(V @ A.T - b) <= max(tol, 1e-9)
    facet = active.sum(axis=0) >= n
    if n >= 3:  # n active points must also span the hyperplane (n = 2: distinct points do)
        for i in np.flatnonzero(facet):
            pts = V[active[:, i]]
            facet[i] = np.linalg.matrix_rank(pts[1:] - pts[0], tol=tol) == n - 1
    # a dropped row that touches P may still be a facet (nearly parallel rows): check it
    facet = cdd_adapter.restore_needed_rows(A, b, facet, active.any(axis=0))
    return HPolytope(A[facet], b[facet], vertices=V)


def _redundancy_by_lp(A: np.ndarray, b: np.ndarray, tol: float,
                      ball: tuple[np.ndarray, float] | None = None) -> HPolytope:
    """``{A x ≤ b}`` (unit rows, distinct normals) without redundant rows, by
    :func:`stmpc.geometry.redundancy.nonredundant_rows` (``ball``: its Chebyshev ball, if
    known)."""
    n = A.shape[1]
    centre, radius = chebyshev_ball(HPolytope(A, b), tol) if ball is None else ball
    if radius == -np.inf:
        return HPolytope.empty(n)
    if radius <= tol or not np.isfinite(radius):
        return HPolytope(A, b)  # flat or unbounded: same set, rows kept
    reach = 1e4 * max(1.0, float(np.abs(b).max()), float(np.abs(centre).max()))
    keep = redundancy.nonredundant_rows(A, b, centre, centre - reach, centre + reach, tol)
    return HPolytope(A[keep], b[keep])


# ---------------------------------------------------------------------------------------------
# set operations


def intersection(P: HPolytope, Q: HPolytope, reduce: bool = False, tol: float = TOL
                 ) -> HPolytope:
    """``P ∩ Q``: stacked rows; with ``reduce=True`` also :func:`remove_redundancy`.

    Fast paths: when the cached vertices of one operand all lie in the other, the result keeps
    them; a planar ``P`` with cached vertices and a ``Q`` of at most 6 rows is clipped row by
    row (:func:`clip`), so the result comes back redundancy-free with its vertices.
    """
    for inner, outer in ((P, Q), (Q, P)):  # one inside the other: keep its vertices
        if inner.vertices is not None and len(inner.vertices) and \
                np.all(contains_point(outer, inner.vertices, tol)):
            return HPolytope(np.vstack([P.A, Q.A]), np.concatenate([P.b, Q.b]),
                             vertices=inner.vertices)
    if P.vertices is not None and P.dim == 2 and Q.n_constraints <= 6 and \
            planar.is_full(P.vertices, tol):
        R = P
        for a, beta in zip(Q.A, Q.b, strict=True):
            R = clip(R, a, beta, tol)
        return R
    R = HPolytope(np.vstack([P.A, Q.A]), np.concatenate([P.b, Q.b]))
    return remove_redundancy(R, tol) if reduce else R


def split_by_halfspace(P: HPolytope, a: np.ndarray, b: float
                       ) -> tuple[HPolytope, HPolytope]:
    """``(P ∩ {a·x ≤ b}, P ∩ {a·x ≥ b})``: closed halves sharing the hyperplane ``a·x = b``."""
    a = np.asarray(a, dtype=float).reshape(1, -1)
    lower = HPolytope(np.vstack([P.A, a]), np.append(P.b, b))
    upper = HPolytope(np.vstack([P.A, -a]), np.append(P.b, -b))
    return lower, upper


def clip(P: HPolytope, a: np.ndarray, b: float, tol: float = TOL) -> HPolytope:
    """``P ∩ {a·x ≤ b}`` without redundant rows and with its vertices (``P`` bounded).

    In the plane, a full-dimensional ``P`` is clipped as a polygon (exact, no LP, no cdd);
    otherwise the stacked rows go through :func:`remove_redundancy`.
    """
    a = np.asarray(a, dtype=float).reshape(-1)
    norm = float(np.linalg.norm(a))
    if norm <= _ZERO_ROW:
        return P if b >= -tol else HPolytope.empty(P.dim)
    a, b = a / norm, float(b) / norm
    V = vertices(P, tol)
    if len(V) == 0:
        return HPolytope.empty(P.dim)
    if P.dim == 2 and planar.is_full(V, tol):
        A2, b2, V2 = planar.clip(*unit_rows(P, tol)[:2], V, a, b, tol)
        if len(V2) == 0:
            return HPolytope.empty(2)
        if not planar.is_full(V2, tol):
            return from_vertices(V2, tol)
        return HPolytope(A2, b2, vertices=V2)
    return remove_redundancy(HPolytope(np.vstack([P.A, a]), np.append(P.b, b)), tol)


def affine_map(P: HPolytope, M: np.ndarray, c: np.ndarray | None = None) -> HPolytope:
    """The image ``{M x + c : x ∈ P}``; ``M`` has shape ``(p, n)``, ``c`` shape ``(p,)``.

    Invertible square ``M``: directly ``{y : A M⁻¹ (y − c) ≤ b}`` (cached vertices mapped
    along). Otherwise the image of the vertices, hulled (``P`` must then be bounded).
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))
    p, n = M.shape
    if n != P.dim:
        raise ValueError(f"affine_map: M is {M.shape} but P lives in R^{P.dim}")
    c = np.zeros(p) if c is None else np.asarray(c, dtype=float).reshape(p)
    if p == n and np.linalg.cond(M) < 1e10:
        A2 = np.linalg.solve(M.T, P.A.T).T
        V2 = None if P.vertices is None else P.vertices @ M.T + c
        return HPolytope(A2, P.b + A2 @ c, vertices=V2)
    V = vertices(P)
    if len(V) == 0:
        return HPolytope.empty(p)
    return from_vertices(V @ M.T + c)


def minkowski_sum(P: HPolytope, Q: HPolytope, tol: float = TOL) -> HPolytope:
    """``P ⊕ Q = {p + q}``, exact, with its vertices cached; both must be bounded.

    In the plane (both full-dimensional) by the support function on the edge normals of both
    (:func:`stmpc.geometry.planar.minkowski`); with a box operand by adding its edges one at a
    time to the other's facets and ridges (:func:`_box_sum_by_segments`, no hull); otherwise,
    or when that construction's consistency checks fail, the hull of the vertex sums (Qhull),
    where a box operand lets most sums be skipped (:func:`_box_sum_candidates`). An empty
    operand gives the empty set.
    """
    if P.dim != Q.dim:
        raise ValueError("minkowski_sum: dimensions differ")
    VP, VQ = vertices(P, tol), vertices(Q, tol)
    if len(VP) == 0 or len(VQ) == 0:
        return HPolytope.empty(P.dim)
    if P.dim == 2 and planar.is_full(VP, tol) and planar.is_full(VQ, tol):
        A, b, V = planar.minkowski(unit_rows(P, tol)[0], VP, unit_rows(Q, tol)[0], VQ, tol)
        return HPolytope(A, b, vertices=V)
    for X, VX, Y in ((P, VP, Q), (Q, VQ, P)):
        box = box_bounds(Y)
        if box is not None and X.dim <= 8:
            AX, bX, _ = unit_rows(X, tol)
            extended = _box_sum_by_segments(AX, bX, VX, *box, tol)
            if extended is None and X.vertices is None:
                # typically redundant rows (a piece cut by a cell): drop them using the
                # vertices just enumerated (incidences, no LP) and try again before a hull
                Xr = remove_redundancy(HPolytope(AX, bX, vertices=VX), tol)
                if Xr.vertices is not None and len(Xr.vertices) > X.dim:
                    extended = _box_sum_by_segments(Xr.A, Xr.b, Xr.vertices, *box, tol)
            if extended is not None:
                A, b, V = extended
                return HPolytope(A, b, vertices=V)
            return from_vertices(_box_sum_candidates(X, VX, *box, tol), tol)
    sums = (VP[:, None, :] + VQ[None, :, :]).reshape(-1, P.dim)
    return from_vertices(sums, tol)


def _box_sum_by_segments(A: np.ndarray, b: np.ndarray, V: np.ndarray, lower: np.ndarray,
                         upper: np.ndarray, tol: float
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(A', b', V')`` of ``P ⊕ box`` for ``P = {x : A x ≤ b}`` with vertex set ``V``, or
    ``None`` when a consistency check fails: the box is its centre plus the segments
    ``[−h_i e_i, h_i e_i]`` (:func:`sum_with_segments`)."""
    half = (upper - lower) / 2
    directions = np.diag(half)[half > tol]
    return sum_with_segments(A, b, V, directions, (lower + upper) / 2, tol)


def sum_with_segments(A: np.ndarray, b: np.ndarray, V: np.ndarray, directions: np.ndarray,
                      centre: np.ndarray, tol: float = TOL
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(A', b', V')`` of ``P ⊕ {c} ⊕ [−d_1, d_1] ⊕ … ⊕ [−d_k, d_k]`` (a zonotope) for
    ``P = {x : A x ≤ b}`` (unit rows) with vertex set ``V``, exactly and without a hull; ``None``
    when a consistency check fails (callers fall back to a hull).

    Adding one segment ``[−d, d]`` keeps every facet, shifted by ``|a·d|``, and adds one facet
    per *silhouette ridge* — two adjacent facets whose normals satisfy
    ``(a_1·d)(a_2·d) < 0`` — with the normal ``|a_2·d| a_1 + |a_1·d| a_2`` (orthogonal to
    ``d``) and the support of ``P`` as offset. ``v ± d`` is a vertex of the sum exactly when a
    facet at ``v`` has ``±a·d > 0`` (the normal cone of ``v`` then holds a direction of that
    sign). Facets are adjacent when they share ``≥ n − 1`` vertices (a ridge in up to 4-D;
    above, the shared vertices must also span ``n − 2`` dimensions). Every new row is a
    supporting hyperplane of the sum (its offset is a support value), so a spurious one cannot
    cut the set. The checks — every facet and every vertex with ``n`` incidences, no vertex
    violating a row — catch a redundant row or a point that is not a vertex of ``{A x ≤ b}``;
    beyond that ``V`` and ``(A, b)`` must describe the same polytope, as they do when ``V`` was
    enumerated from ``(A, b)``.
    """
    n = A.shape[1]
    eps = 1e-9 * max(1.0, float(np.abs(V).max()))
    incident = np.abs(V @ A.T - b) <= eps
    if not (np.all(incident.sum(axis=0) >= n) and np.all(incident.sum(axis=1) >= n)):
        return None
    for d in np.atleast_2d(directions):
        dd = float(d @ d)
        if dd <= tol * tol:
            continue
        ad = A @ d
        small = _ZERO_ROW * np.sqrt(dd)
        pos, neg = np.nonzero(ad > small)[0], np.nonzero(ad < -small)[0]
        A_new, b_new = A, b + np.abs(ad)
        if len(pos) and len(neg):
            shared = incident[:, pos].T.astype(np.int32) @ incident[:, neg].astype(np.int32)
            p, q = np.nonzero(shared >= n - 1)
            first, second = pos[p], neg[q]
            if n > 4 and len(first):
                common = [V[incident[:, j] & incident[:, k]] for j, k in zip(first, second,
                                                                             strict=True)]
                ridge = np.array([np.linalg.matrix_rank(c[1:] - c[0], tol=10 * eps) >= n - 2
                                  for c in common])
                first, second = first[ridge], second[ridge]
            if len(first):
                R = np.abs(ad[second])[:, None] * A[first] + np.abs(ad[first])[:, None] * \
                    A[second]
                R -= np.outer(R @ d / dd, d)
                norms = np.linalg.norm(R, axis=1)
                R = R[norms > _ZERO_ROW] / norms[norms > _ZERO_ROW, None]
                A_new = np.vstack([A, R])
                b_new = np.concatenate([b_new, (V @ R.T).max(axis=0)])
        up = (incident & (ad > small)).any(axis=1)
        down = (incident & (ad < -small)).any(axis=1)
        V = np.vstack([V[up] + d, V[down] - d])
        A, b = A_new, b_new
        eps = 1e-9 * max(1.0, float(np.abs(V).max()))
        slack = V @ A.T - b
        if np.any(slack > 10 * eps):
            return None
        incident = np.abs(slack) <= eps
        if not np.all(incident.sum(axis=0) >= n):
            return None
    b = b + A @ centre
    scale = max(1.0, float(np.abs(b).max()))
    _, first = np.unique(np.round(np.c_[A, b / scale], 10), axis=0, return_index=True)
    first = np.sort(first)
    return A[first], b[first], V + centre


def _box_sum_candidates(P: HPolytope, V: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                        tol: float) -> np.ndarray:
    """The sums ``v + w`` (``v`` a vertex of ``P``, ``w`` a corner of the box) that can be
    vertices of ``P ⊕ box``.

    ``v + w`` is a vertex only if some direction ``d`` with the sign pattern ``σ`` of the corner
    ``w`` (strictly) is normal to ``P`` at ``v``, i.e. lies in the cone of the rows active at
    ``v``; that needs, for every coordinate ``i``, an active row whose ``i``-th entry has the
    sign ``σ_i``. Sums failing this necessary condition are dropped (never a true vertex).
    """
    n = V.shape[1]
    A, b, _ = unit_rows(P, tol)
    # generous activity test: counting a row as active only keeps more candidates
    active = V @ A.T - b >= -1e-6 * (1.0 + np.abs(b))
    pos = (active[:, :, None] & (A[None] > _ZERO_ROW)).any(axis=1)
    neg = (active[:, :, None] & (A[None] < -_ZERO_ROW)).any(axis=1)
    flat = upper - lower <= tol  # a degenerate side: one corner, no sign condition
    pos, neg = pos | flat, neg | flat
    upper_side = np.array(np.meshgrid(*[[False, True]] * n, indexing="ij")).reshape(n, -1).T
    ok = np.all(np.where(upper_side[None], pos[:, None, :], neg[:, None, :]), axis=2)
    ok &= ~np.any(upper_side[None] & flat[None, None, :], axis=2)
    corners = np.where(upper_side, upper, lower)
    return (V[:, None, :] + corners[None]).reshape(-1, n)[ok.reshape(-1)]


def pontryagin_difference(P: HPolytope, W: HPolytope, tol: float = TOL) -> HPolytope:
    """``P ⊖ W = {x : x + W ⊆ P} = {x : A_i x ≤ b_i − h_W(A_i)}`` (exact, unit rows of ``P``).

    ``h_W`` is closed-form for a box or cached vertices. An empty ``W`` gives ``Rⁿ``; a ``W``
    unbounded along some row of ``P`` gives the empty set. Redundant rows are not removed.
    """
    A, b, empty = unit_rows(P, tol)
    n = P.dim
    if empty:
        return HPolytope.empty(n)
    if A.shape[0] == 0:
        return HPolytope(A, b)
    h = support(W, A, tol)
    if np.all(h == -np.inf):
        return HPolytope.whole_space(n)
    if np.any(h == np.inf):
        return HPolytope.empty(n)
    return HPolytope(A, b - h)


def project(P: HPolytope, keep: int, tol: float = TOL) -> HPolytope:
    """The projection ``{x_{1:keep} : x ∈ P}`` of ``P ⊂ Rⁿ`` onto its first ``keep`` coordinates.

    Exact. For a bounded ``P`` in dimension ``n ≤ 8`` the vertices are enumerated (cdd),
    projected and hulled (Qhull): the result is minimal and carries its vertices. Otherwise
    (unbounded, or higher dimension) cdd's block elimination followed by canonicalisation.
    Measured (``scripts/bench_geometry.py``, median of 5 random lifted sets): the vertex route
    is 1.2–2.5× faster for n = 3 (2+1) and 5–9× faster for n = 6 (4+2).
    """
    n = P.dim
    if not 1 <= keep <= n:
        raise ValueError(f"project: keep must be in 1..{n}, got {keep}")
    if keep == n:
        return P
    if P.vertices is not None:
        return from_vertices(P.vertices[:, :keep], tol)
    A, b, empty = unit_rows(P, tol)
    if empty:
        return HPolytope.empty(keep)
    if A.shape[0] == 0:
        return HPolytope.whole_space(keep)
    if n <= 8:
        points, rays, lines = cdd_adapter.h_to_v(A, b)
        if not (len(rays) or len(lines)):
            if len(points) == 0:
                return HPolytope.empty(keep)
            return from_vertices(points[:, :keep], tol)
    A2, b2 = cdd_adapter.eliminate(A, b, list(range(keep, n)))
    try:
        A2, b2 = cdd_adapter.canonical_h(A2, b2)
    except SolverError:  # cdd's LPs cycled: the same set, reduced by HiGHS LPs instead
        A2, b2, empty = unit_rows(HPolytope(A2, b2), tol)
        if empty:
            return HPolytope.empty(keep)
        R = remove_redundancy(HPolytope(A2, b2), tol, method="lp")
        A2, b2 = R.A, R.b
    A2, b2, empty = unit_rows(HPolytope(A2, b2), tol)
    return HPolytope.empty(keep) if empty else HPolytope(A2, b2)


def preimage_robust(
    S: HPolytope,
    A: np.ndarray,
    B: np.ndarray,
    U: HPolytope,
    W: HPolytope | None,
    tol: float = TOL,
) -> HPolytope:
    """Robust one-step preimage ``RPre(S) = {x : ∃u ∈ U, A x + B u ⊕ W ⊆ S}`` (DESIGN.md §3.1).

    Computed exactly as the projection onto ``x`` of the lifted polytope
    ``{(x, u) : A_S (A x + B u) ≤ b_S − h_W(A_S),  A_U u ≤ b_U}``, i.e. of
    ``A x + B u ∈ S ⊖ W``, ``u ∈ U``. ``A`` is ``(n, n)``, ``B`` ``(n, m)``, ``U ⊂ Rᵐ``,
    ``W ⊂ Rⁿ`` (``None``: no disturbance). Not intersected with the state constraints.

    When ``A`` is invertible and ``U`` a box the same set is ``A⁻¹((S ⊖ W) ⊕ (−B U))`` with
    ``−B U`` a zonotope, computed without a lift, a projection or a hull
    (:func:`sum_with_segments`, falling back to the projection if its checks fail).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    target = S if W is None else pontryagin_difference(S, W, tol)
    AS, bS, empty = unit_rows(target, tol)
    if empty:
        return HPolytope.empty(n)
    if n > 2:
        blocks = product.dynamics_blocks(A, B, AS, U.A)
        if len(blocks) > 1:
            return _preimage_by_blocks(AS, bS, A, B, U, blocks, tol)
    direct = _preimage_by_zonotope(AS, bS, A, B, U, tol)
    if direct is not None:
        return direct
    lifted = HPolytope(
        np.vstack([np.hstack([AS @ A, AS @ B]), np.hstack([np.zeros((U.n_constraints, n)), U.A])]),
        np.concatenate([bS, U.b]),
    )
    return project(lifted, n, tol)


def _preimage_by_blocks(AS: np.ndarray, bS: np.ndarray, A: np.ndarray, B: np.ndarray,
                        U: HPolytope, blocks: list[tuple[np.ndarray, np.ndarray]], tol: float
                        ) -> HPolytope:
    """The pre-image of ``{y : AS y ≤ bS}`` (``W`` already subtracted) as the product of the
    pre-images of its factors, for dynamics, target and ``U`` that split into the ``blocks``
    (:func:`stmpc.geometry.product.dynamics_blocks`). Exact: with ``x = (x_1, …, x_k)``,
    ``u = (u_1, …, u_k)`` and no row across blocks, ``∃u`` splits into one ``∃u_j`` per block."""
    n = A.shape[0]
    parts = []
    for states, inputs in blocks:
        rows = product.rows_in(AS, states)
        if len(rows) == 0:
            continue  # no constraint on this block: its pre-image is the whole block
        T = HPolytope(AS[np.ix_(rows, states)], bS[rows])
        if len(inputs):
            urows = product.rows_in(U.A, inputs)
            Uk = HPolytope(U.A[np.ix_(urows, inputs)], U.b[urows])
            Bk = B[np.ix_(states, inputs)]
        else:  # no input acts here: a zero input keeps the formula
            Uk, Bk = HPolytope.box(np.zeros(1), np.zeros(1)), np.zeros((len(states), 1))
        parts.append((states, preimage_robust(T, A[np.ix_(states, states)], Bk, Uk, None, tol)))
    return product.embed(parts, n)


def _preimage_by_zonotope(AS: np.ndarray, bS: np.ndarray, A: np.ndarray, B: np.ndarray,
                          U: HPolytope, tol: float) -> HPolytope | None:
    """``A⁻¹(T ⊕ (−B U))`` for ``T = {y : AS y ≤ bS}`` and a box ``U`` (``None`` when ``A`` is
    singular or ill-conditioned, ``U`` not a box, ``T`` unbounded or flat, or a check fails)."""
    n = A.shape[0]
    box = box_bounds(U)
    if box is None or A.shape != (n, n) or np.linalg.cond(A) > 1e10:
        return None
    try:
        points, rays, lines = cdd_adapter.h_to_v(AS, bS)
    except SolverError:
        return None
    if len(rays) or len(lines) or len(points) <= n:
        return None
    V = _dedupe_points(points, TOL)
    incident = np.abs(V @ AS.T - bS) <= 1e-9 * max(1.0, float(np.abs(V).max()))
    facets = incident.sum(axis=0) >= n  # the other rows are redundant
    lower, upper = box
    half = (upper - lower) / 2
    directions = (B * half).T[half > tol]
    summed = sum_with_segments(AS[facets], bS[facets], V, directions, -B @ ((lower + upper) / 2),
                               tol)
    if summed is None:
        return None
    AZ, bZ, VZ = summed
    rows = AZ @ A
    norms = np.linalg.norm(rows, axis=1)
    return HPolytope(rows / norms[:, None], bZ / norms, vertices=np.linalg.solve(A, VZ.T).T)
