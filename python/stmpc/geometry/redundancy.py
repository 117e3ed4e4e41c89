"""Redundancy removal by LPs (Clarkson's algorithm), without a vertex enumeration.

A row ``a_i·x ≤ b_i`` of ``P = {x : A x ≤ b}`` is *redundant* when dropping it leaves the set
unchanged, i.e. when ``max {a_i·x : A_{−i} x ≤ b_{−i}} ≤ b_i``. Testing every row against all
the others costs ``m`` LPs with ``m − 1`` rows; Clarkson's algorithm (K. L. Clarkson, "More
output-sensitive geometric algorithms", FOCS 1994; the form used by Fukuda's polyhedral FAQ)
tests row ``i`` only against the facets ``K`` found so far:

1. an interior point ``c`` (the Chebyshev centre, one LP);
2. ray shooting from ``c``: along a direction ``d`` the first row hit, ``argmin_{a_j·d > 0}
   (b_j − a_j·c) / (a_j·d)``, is a facet when the minimum is attained once. The normals
   ``d = a_i`` certify most facets with one matrix product, no LP;
3. for each row ``i`` still undecided: ``x* = argmax {a_i·x : x ∈ K ∩ box}`` (the box only
   keeps the LP bounded; it contains ``P``). If ``a_i·x* ≤ b_i − margin`` the row is redundant
   (redundant for ``K ⊆ rows``, hence for all); otherwise the ray from ``c`` to ``x*`` leaves
   ``P`` through a facet ``f``, which joins ``K``, and row ``i`` is tested again (at most once
   per facet found).

So the number of LPs is ``m + (number of facets)``, each with at most ``|K| + n`` rows. Before
that, a row redundant already for the box of the polytope's own axis rows (``±e_j``, e.g. the
state box ``X``) is dropped by a closed form (:func:`box_redundant`, same margin): on the
coupled chain at n = 6, 1,804 of the 2,633 rows dropped.

Soundness: a row is dropped only on an LP optimum ``≤ b_i − margin`` over a *subset* of the
rows, with ``margin = DROP_MARGIN · (1 + |b_i|)`` larger than HiGHS' optimality and feasibility
tolerances (~1e-7): an optimum reported that far below ``b_i`` certifies redundancy even if
the solver's answer is off by its tolerance, so dropping never enlarges the set (a row that is
tighter by ~1e-7 among nearly parallel rows is kept, not dropped). A row redundant by less
than the margin is kept, and keeping a redundant row (or a tie in the ray shooting) changes
nothing. An LP failure keeps the row (and raises nothing): the result is then still the same
set, only not minimal.

Faster, same answer (the default, :data:`METHOD` ``"minrep"``): DAQP's ``minrep``
(:mod:`stmpc.geometry.minrep`, dense active-set LPs in C) *proposes* the redundant rows, and
each proposed row is dropped only on the same certificate, an LP optimum over the rows it
keeps (a subset) below ``b_i − margin`` — one warm-started HiGHS LP per proposed row instead
of ``m + #facets`` fresh ones, or none where DAQP's own multipliers already bound the
maximum by weak duality (:func:`stmpc.geometry.dense_lp.support_bounds`: every proposed row
on the chain). A proposal that fails a certificate (it dropped a facet) is
discarded and Clarkson's algorithm decides. On the coupled chain's polytopes (n = 6, 8: 144
and 151 polytopes, 7,816 and 10,966 rows) the result is identical row for row, every proposal
certified, 1.0 → 0.06 s and 1.8 → 0.11 s (0.25 and 0.33 s with HiGHS certifying every row).

Measured against the vertex route of :func:`stmpc.geometry.ops.remove_redundancy` (cdd's
``h_to_v`` + incidence): see ``docs/DESIGN.md`` ("Set representation at scale").
"""

from __future__ import annotations

import numpy as np

from stmpc.geometry import dense_lp, minrep
from stmpc.geometry.lp import maximize_many, solve_lp

#: Relative margin below ``b_i`` that an LP optimum must reach for row ``i`` to be dropped
#: (module docstring: a tolerance-aware redundancy certificate).
DROP_MARGIN = 1e-6


def _first_hit(A: np.ndarray, b: np.ndarray, c: np.ndarray, D: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """For each ray ``c + s d`` (rows ``d`` of ``D``) the row hit first and whether the hit is
    unique (``(k,)`` indices, ``(k,)`` booleans; index ``-1`` when no row lies ahead)."""
    slack = b - A @ c  # > 0 for an interior c
    speed = D @ A.T  # (k, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(speed > 1e-12, slack[None, :] / speed, np.inf)
    first = np.argmin(s, axis=1)
    best = s[np.arange(len(D)), first]
    ahead = np.isfinite(best)
    scale = np.maximum(np.abs(best), 1e-12)
    ties = (s <= best[:, None] + 1e-9 * scale[:, None]).sum(axis=1)
    return np.where(ahead, first, -1), ahead & (ties == 1)


def box_redundant(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Boolean mask of the rows that are redundant for the box cut out by the polytope's own
    axis rows (``±e_j`` exactly): ``max_{box} a_i·x ≤ b_i − margin`` certifies the row as
    redundant without an LP (the box contains the polytope). Unit rows with distinct normals
    (one row per axis direction); no axis rows: nothing is marked."""
    m, n = A.shape
    nonzero = A != 0.0
    single = nonzero.sum(axis=1) == 1
    axis = np.argmax(nonzero, axis=1)
    upper_row = single & (A[np.arange(m), axis] == 1.0)
    lower_row = single & (A[np.arange(m), axis] == -1.0)
    if not (upper_row.any() or lower_row.any()):
        return np.zeros(m, dtype=bool)
    hi = np.full(n, np.inf)
    lo = np.full(n, -np.inf)
    np.minimum.at(hi, axis[upper_row], b[upper_row])
    np.maximum.at(lo, axis[lower_row], -b[lower_row])
    with np.errstate(invalid="ignore"):
        top = np.where(A > 0, A * hi, np.where(A < 0, A * lo, 0.0)).sum(axis=1)
    return (top <= b - DROP_MARGIN * (1.0 + np.abs(b))) & ~upper_row & ~lower_row


#: How the rows to drop are found: ``"minrep"`` (DAQP proposes, weak-duality bounds or HiGHS
#: LPs certify; :func:`_certified_proposal`) or ``"clarkson"`` (:func:`_clarkson`).
METHOD = "minrep"


def nonredundant_rows(A: np.ndarray, b: np.ndarray, centre: np.ndarray, lower: np.ndarray,
                      upper: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Boolean mask of the rows of ``{x : A x ≤ b}`` (unit rows, distinct normals) to keep: the
    facets, and any row not certified redundant (module docstring).

    ``centre`` must be an interior point (``A c < b``), ``[lower, upper]`` a box containing the
    polytope (it bounds Clarkson's LPs). Shapes: ``A`` ``(m, n)``, ``b`` ``(m,)``, the rest
    ``(n,)``. Rows redundant for the box of the polytope's own axis rows go first, in closed
    form; then :data:`METHOD`, with Clarkson's algorithm as the fallback.
    """
    decided = box_redundant(A, b)  # redundant for the axis rows' box: dropped without an LP
    if METHOD == "minrep":
        radius = np.maximum(np.abs(lower), np.abs(upper))
        keep = _certified_proposal(A, b, ~decided, radius)
        if keep is not None:
            return keep
    return _clarkson(A, b, centre, lower, upper, decided, tol)


def _certified_proposal(A: np.ndarray, b: np.ndarray, rows: np.ndarray, radius: np.ndarray
                        ) -> np.ndarray | None:
    """Keep-mask from DAQP's proposal (:mod:`stmpc.geometry.minrep`) over the candidate
    ``rows``: the proposed rows are dropped only when each ``max {a_i·x : kept rows}`` lies
    below ``b_i`` by the margin (:data:`DROP_MARGIN`) — redundant for a subset of the rows,
    hence for all — bounded above by weak duality from DAQP's multipliers
    (:func:`stmpc.geometry.dense_lp.support_bounds`, ``radius`` bounding the coordinates of
    the polytope) or, where those do not certify, by a HiGHS LP. ``None`` (Clarkson then
    decides) when DAQP gives no proposal, or when a proposed row fails the test or its LP
    fails (the proposal dropped a facet)."""
    idx = np.flatnonzero(rows)
    proposed = minrep.proposed_redundant(A[idx], b[idx])
    if proposed is None:
        return None
    keep = np.zeros(len(b), dtype=bool)
    keep[idx] = True
    drop, kept = idx[proposed], idx[~proposed]
    if len(drop) == 0:
        return keep
    if len(kept) == 0:
        return keep  # nothing to certify against: keep every candidate
    limit = b[drop] - DROP_MARGIN * (1.0 + np.abs(b[drop]))
    bounds, _ = dense_lp.support_bounds(A[kept], b[kept], A[drop], radius)
    certified = bounds <= limit  # by DAQP's duals (weak duality); the rest by HiGHS
    rest = np.flatnonzero(~certified)
    if len(rest):
        values, statuses = maximize_many(A[kept], b[kept], A[drop[rest]])
        optimal = np.array([st == "optimal" for st in statuses], dtype=bool)
        with np.errstate(invalid="ignore"):
            certified[rest] = optimal & (values <= limit[rest])
    if not certified.all():  # a wrong proposal: the kept rows miss a facet, so let Clarkson
        return None  # decide (the certified drops alone would be sound, but not minimal)
    keep[drop] = False
    return keep


def _clarkson(A: np.ndarray, b: np.ndarray, centre: np.ndarray, lower: np.ndarray,
              upper: np.ndarray, decided: np.ndarray, tol: float) -> np.ndarray:
    """Clarkson's algorithm (module docstring) on the rows not yet ``decided`` (dropped)."""
    m, n = A.shape
    facet = np.zeros(m, dtype=bool)
    decided = decided.copy()
    hit, unique = _first_hit(A, b, centre, A)
    facet[hit[unique]] = True
    facet &= ~decided
    decided |= facet
    bounds = list(zip(lower, upper, strict=True))
    for i in range(m):
        if decided[i]:
            continue
        for _ in range(m):
            K = np.flatnonzero(facet)
            res = solve_lp(-A[i], A[K], b[K], bounds=bounds)
            if res.status != "optimal":  # keep the row: same set, maybe not minimal
                facet[i] = True
                break
            x = res.x
            if A[i] @ x <= b[i] - DROP_MARGIN * (1.0 + abs(b[i])):
                break  # redundant, with a margin beyond the LP's tolerance
            if A[i] @ x <= b[i] + tol:
                facet[i] = True  # redundant or nearly so: kept (same set, maybe not minimal)
                break
            f, ok = _first_hit(A, b, centre, (x - centre)[None])
            f, ok = int(f[0]), bool(ok[0])
            if f < 0 or f == i or not ok or facet[f]:
                facet[i] = True  # i itself, or a tie: keeping i is always safe
                break
            facet[f] = True
            decided[f] = True
        decided[i] = True
    return facet
