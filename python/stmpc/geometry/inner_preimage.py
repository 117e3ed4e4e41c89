"""A sound *inner* robust pre-image by LPs, without vertex enumeration (DESIGN.md §3.1).

``RPre(S) = {x : ∃u ∈ U, A x + B u ∈ S ⊖ W}`` is the projection onto ``x`` of the lifted
polytope ``L = {(x, u) : C x + D u ≤ d}`` with ``C = [A_T A; 0]``, ``D = [A_T B; A_U]``,
``d = [b_T; b_U]`` (``T = S ⊖ W = {A_T y ≤ b_T}``, exact in H-form). The exact projection needs
the ridges of ``T ⊕ (−B U)`` (or a Fourier–Motzkin/vertex elimination), whose size explodes on
coupled dynamics in 4+ dimensions (``docs/DESIGN.md`` §5a). This module computes instead

    Q = y + M Q₀ ⊆ RPre(S),      Q₀ = {z : A_T A z ≤ b_T − A_T B u*}

— an affine image of the pre-image for the one input ``u*`` (the ``u`` part of the Chebyshev
centre of ``L``), so ``Q = {x : H₀ M⁻¹ (x − y) ≤ h₀}`` has the rows of ``S`` mapped (never more
rows than ``S``) — with ``(M, y)`` as large as possible such that an *affine selector*
``u(z) = Γ z + β`` keeps ``(y + M z, u(z)) ∈ L`` for every ``z ∈ Q₀``. By Farkas' lemma (Q₀
nonempty and bounded) that holds iff some ``Λ ≥ 0`` has

    Λ H₀ = C M + D Γ,      Λ h₀ ≤ d − C y − D β          (H₀ z ≤ h₀ the rows of Q₀),

which is *linear* in ``(Λ, M, y, Γ, β)`` (the encoding of H-polytope-in-projection containment
of Sadraddini & Tedrake, "Linear encodings for polytope containment problems", CDC 2019, with
the projection's lifting restricted to an affine map). ``(M, y, Γ, β) = (I, 0, 0, u*)`` is
feasible, so ``Q ⊇ Q₀`` (never worse than fixing the input).

Two solvers of that LP (:data:`METHOD`): ``"farkas"`` (default) — one sparse LP over
``(Λ, M, y, Γ, β)`` (:func:`_largest_scale`, objective ``trace M``), where row ``i`` of ``L``
may combine only the few (:data:`NEIGHBOURS_PER_DIM` · n) rows of ``Q₀`` closest in angle to it
(:func:`_multiplier_support`: fixing the other multipliers at zero only shrinks the LP's
feasible set, so the result stays sound); ``"cuts"`` — cutting planes
(:func:`_largest_scale_by_cuts`): a master LP over ``(M, y, Γ, β)`` only, the containment
asked at finitely many points of ``Q₀``, each round adding for every violated row the
maximiser over ``Q₀`` of its current direction; at the end the separation LPs' duals are the
multipliers ``Λ``. The cutting-plane objective is ``Σ log M_kk`` by tangents (the log-volume
for a diagonal or triangular ``M``; for a full ``M`` a proxy that rewards growth along the
axes).

Soundness (direction **inner**): every ``x ∈ Q`` has ``u = u(z) ∈ U`` with
``A x + B u ∈ S ⊖ W``, so ``Q ⊆ RPre(S)``. The LPs' solution is not trusted: ``Λ`` is clipped
to ``≥ 0``, the equality residual ``R = Λ H₀ − C M − D Γ`` is bounded on the bounding box of
``Q₀`` (``|R z| ≤ |R| |z|``) and ``Λ h₀ + |R| ρ ≤ d − C y − D β`` is checked in floating
point (the LPs keep a relative margin :data:`MARGIN` so that it passes); a solution off by
the solver's tolerances is first blended with a strictly feasible shrunk template
(:func:`_toward_template`, everything is linear in the unknowns) and checked again; if that
fails too, ``Q₀`` itself (exact for ``u*``) is returned. The affine selector is what makes
the set smaller than the exact pre-image (a piecewise selector would be exact).

Measured (coupled chain, ``n = 4``, ten backward steps from the target box, signed depth of
``x0 = 0`` in the last set; ``docs/DESIGN.md`` §5a): ``M`` diagonal stagnates at −2.3 (the
sets stop growing toward ``x0``), lower-triangular reaches +0.40, full +0.65 (chosen); the
exact route with the row knob (60) peaks at +0.12. Whole feasible sets of the ``coupled``
family of ``scripts/bench.py`` (T = 15), cutting planes against the restricted Farkas LP
(``NEIGHBOURS_PER_DIM = 1``): n = 4 3.4 → 1.8 s, n = 6 18.5 → 10.1 s, n = 8 80 → 23 s, the
share of 20,000 points of ``x0 + [−1.5, 1.5]ⁿ`` inside the sets at ``t = 0`` 0.609 → 0.614
(n = 4) and 0.475 → 0.478 (n = 6): faster and no smaller. The unrestricted Farkas LP (every
multiplier) is as large and slower (n = 8: 92 s). Solved without simplex scaling: with HiGHS'
default scaling a 126-row instance at n = 12 took 80 s and ended not optimal, unscaled 1.0 s
(:data:`TIME_LIMIT` and one scaled retry cover the LPs that still fail). Priced by Dantzig's
rule rather than HiGHS' dual steepest edge: at n = 12 every containment LP of the chain ends
optimal (70 LPs, 39 s in all) where the default stalled on a quarter of them at the time limit
(205 s, 18 pre-images left at ``Q₀``); the blend then certifies the 18 whose answers missed the
check by 2–6e-7. Without presolve (same optima): 2.0× faster at n = 6 and 8, 2.9× at n = 12.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from stmpc.geometry import dense_lp, ops
from stmpc.geometry.lp import (
    IncrementalLP,
    maximize_many,
    maximize_many_with_duals,
    solve_lp,
    solve_sparse_lp,
)
from stmpc.geometry.polytope import HPolytope

#: Relative margin kept on the right-hand sides of the containment LP (HiGHS' feasibility
#: tolerance is ~1e-7 absolute; the a-posteriori check decides, this only makes it pass).
MARGIN = 1e-6

#: Upper bound on the scale ``λ`` (the pre-image is bounded, this only keeps the LP bounded
#: when ``S`` is degenerate).
MAX_SCALE = 1e3

#: Shape of the map ``M`` in ``Q = y + M Q₀``: ``"scale"`` (``λ I``, Farkas only),
#: ``"diagonal"``, ``"lower"`` (triangular, cuts only) or ``"full"``.
MAP = "full"

#: How the containment LP is solved: ``"farkas"`` (one sparse LP with the multipliers of
#: :data:`NEIGHBOURS_PER_DIM`, :func:`_largest_scale`, any :data:`MAP`) or ``"cuts"``
#: (cutting planes over a small master LP, :func:`_largest_scale_by_cuts`).
METHOD = "farkas"

#: Objective of the cutting-plane master: ``"volume"`` (``Σ log s_k``, by the tangents at
#: :data:`TANGENTS`) or ``"trace"`` (``Σ s_k``).
OBJECTIVE = "volume"
TANGENTS = (0.25, 0.5, 0.7, 0.85, 1.0, 1.2, 1.5, 2.0, 3.0, 5.0)

#: Seconds allowed to the Farkas LP; beyond, the fixed-input template ``Q₀`` is used (sound,
#: smaller). A safety net: on the 12-state chain every LP now ends optimal within ~0.5 s
#: (Dantzig pricing, no presolve); with HiGHS' defaults a quarter of them ran into it.
TIME_LIMIT = 5.0

#: Rounds of cutting planes before giving up (then the fixed-input template is used).
MAX_ROUNDS = 60

#: Multipliers per row of the lifted set in the Farkas LP, per state dimension: row ``i`` may
#: combine the ``max(2, round(NEIGHBOURS_PER_DIM · n))`` rows of ``Q₀`` closest in angle
#: (:func:`_multiplier_support`; ``0``: all, the full encoding). ``1/3`` (2 at n = 4, 6; 3 at
#: n = 8; 4 at n = 12) gives the same optimum as ``1`` on every containment LP of the chain
#: at n = 8 and 12 (the sum of the traces to 1e-4), 1.5× and 1.7× faster.
NEIGHBOURS_PER_DIM = 1.0 / 3.0


@dataclass(frozen=True, eq=False)
class InnerPreimage:
    """The result of :func:`preimage_inner`: ``polytope ⊆ RPre(S)``, the scale ``λ`` of the
    fixed-input template (``0``: empty) and whether the LP's certificate was accepted
    (``False``: the template ``Q₀`` itself, or empty)."""

    polytope: HPolytope
    scale: float
    certified: bool


def preimage_inner(S: HPolytope, A: np.ndarray, B: np.ndarray, U: HPolytope,
                   W: HPolytope | None, tol: float = ops.TOL) -> InnerPreimage:
    """An inner approximation of ``RPre(S) = {x : ∃u ∈ U, A x + B u ⊕ W ⊆ S}`` (module
    docstring); ``A`` ``(n, n)`` invertible, ``B`` ``(n, m)``, ``S`` and ``U`` bounded.

    Returns an empty polytope when the lifted set has no interior (the caller drops
    members without interior anyway, DESIGN.md §3.1).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    target = S if W is None else ops.pontryagin_difference(S, W, tol)
    AT, bT, empty = ops.unit_rows(target, tol)
    AU, bU, u_empty = ops.unit_rows(U, tol)
    if empty or u_empty or AT.shape[0] == 0:
        return InnerPreimage(HPolytope.empty(n), 0.0, False)
    C = np.vstack([AT @ A, np.zeros((AU.shape[0], n))])
    D = np.vstack([AT @ B, AU])
    d = np.concatenate([bT, bU])
    # the input u*: Chebyshev centre of the lifted set (rows scaled to unit norm in (x, u))
    lifted = HPolytope(np.hstack([C, D]), d)
    centre, radius = ops.chebyshev_ball(lifted, tol)
    if not radius > tol:
        return InnerPreimage(HPolytope.empty(n), 0.0, False)
    u_star = centre[n:]
    H0 = AT @ A
    norms = np.linalg.norm(H0, axis=1)
    H0, h0 = H0 / norms[:, None], (bT - AT @ B @ u_star) / norms
    template = HPolytope(H0, h0)
    found = _largest_scale(H0, h0, C, D, d) if METHOD == "farkas" else \
        _largest_scale_by_cuts(H0, h0, C, D, d, centre[:n])
    if found is not None:
        Mmap, y, G, beta, Lam = found
        box = _box(template)
        accepted = _certified(H0, h0, C, D, d, Mmap, y, G, beta, Lam, box)
        if not accepted:  # off by the solver's tolerances: a little toward the template
            Mmap, y, G, beta, Lam = _toward_template(found, H0, h0, C, D, d, centre[:n],
                                                     u_star, box)
            accepted = _certified(H0, h0, C, D, d, Mmap, y, G, beta, Lam, box)
        if accepted and np.linalg.cond(Mmap) < 1e8:
            # Q = y + M Q0 = {x : H0 M⁻¹ (x − y) ≤ h0}
            rows = np.linalg.solve(Mmap.T, H0.T).T
            scale = float(abs(np.linalg.det(Mmap)) ** (1.0 / n))
            return InnerPreimage(HPolytope(rows, h0 + rows @ y), scale, True)
    return InnerPreimage(template, 1.0, False)


#: Shrink of the template about its interior point in the fallback solution that
#: :func:`_toward_template` blends with (its rows then have a slack of ``SHRINK`` times their
#: depth).
SHRINK = 1e-3


def _toward_template(found, H0, h0, C, D, d, z_centre, u_star, box):
    """The LP's solution moved toward a strictly feasible one, by the least amount that the
    certificate bound allows.

    Every condition of the Farkas system is linear in ``(Λ, M, y, Γ, β)``, and the shrunk
    template ``z_c + (1 − ε)(Q₀ − z_c)`` with the fixed input (``M₀ = (1 − ε) I``,
    ``y₀ = ε z_c``, ``Γ₀ = 0``, ``β₀ = u*``, ``Λ₀`` the own row of each target row) satisfies
    them with a slack ``s₀ > 0`` on every row (``z_c``: an interior point of ``Q₀``, ``u*``
    interior to ``U``). The bound of :func:`_certified` is convex in the blend, so with the
    LP's excesses ``e`` (a few 1e-7 from HiGHS' tolerances) the blend
    ``θ·solution + (1 − θ)·fallback`` with ``θ = min s₀ / (e + s₀)`` over the rows with
    ``e > 0`` passes — it is checked again by :func:`_certified`, which decides."""
    Mmap, y, G, beta, Lam = found
    n = H0.shape[1]
    r, q = C.shape[0], H0.shape[0]
    eps = SHRINK
    M0, y0, G0, beta0 = (1.0 - eps) * np.eye(n), eps * z_centre, np.zeros_like(G), u_star
    Lam0 = np.zeros((r, q))
    own = np.linalg.norm(C, axis=1) > 0.0  # target rows: C_i = |C_i| H0_i, row i of Q0
    Lam0[np.flatnonzero(own), np.flatnonzero(own)] = (1.0 - eps) * np.linalg.norm(C[own], axis=1)
    lhs1 = _certificate_bound(H0, h0, C, D, Mmap, y, G, beta, Lam, box)
    lhs0 = _certificate_bound(H0, h0, C, D, M0, y0, G0, beta0, Lam0, box)
    excess, slack = lhs1 - d, d - lhs0
    if not (np.all(np.isfinite(excess)) and np.all(slack > 0.0)):
        return found
    bad = excess > 0.0
    theta = float(np.min(slack[bad] / (excess[bad] + slack[bad]))) if bad.any() else 1.0
    theta *= 1.0 - 1e-9
    return (theta * Mmap + (1 - theta) * M0, theta * y + (1 - theta) * y0,
            theta * G + (1 - theta) * G0, theta * beta + (1 - theta) * beta0,
            theta * Lam + (1 - theta) * Lam0)


def _multiplier_support(H0: np.ndarray, C: np.ndarray, neighbours: int) -> np.ndarray:
    """Boolean ``(r, q)``: which multipliers ``Λ_ij`` are variables. A row of ``C`` over the
    target (nonzero) may combine the ``neighbours`` rows of ``H₀`` closest in angle to it (its
    own facet and the adjacent ones, where ``max (C_i M + D_i Γ)·z`` is attained for a map
    near the identity); a row over ``U`` alone (zero in ``C``) may combine all. Fixing the
    others at zero only shrinks the LP's feasible set: still sound, possibly smaller."""
    r, q = C.shape[0], H0.shape[0]
    if neighbours <= 0 or neighbours >= q:
        return np.ones((r, q), dtype=bool)
    norms = np.linalg.norm(C, axis=1)
    over_target = norms > 0.0
    mask = np.ones((r, q), dtype=bool)
    cos = (C[over_target] / norms[over_target, None]) @ H0.T
    nearest = np.argsort(-cos, axis=1)[:, :neighbours]
    sub = np.zeros((int(over_target.sum()), q), dtype=bool)
    np.put_along_axis(sub, nearest, True, axis=1)
    mask[over_target] = sub
    return mask


def _largest_scale(H0: np.ndarray, h0: np.ndarray, C: np.ndarray, D: np.ndarray,
                   d: np.ndarray, shape: str | None = None, neighbours: int | None = None):
    """``(M, y, Γ, β, Λ)`` maximising ``trace M`` subject to the Farkas conditions of the module
    docstring (one sparse LP), or ``None`` when the LP does not end optimal. ``shape``:
    ``"scale"`` (``M = λ I``), ``"diagonal"`` or ``"full"`` (default :data:`MAP`);
    ``neighbours``: :func:`_multiplier_support` (default ``max(2, round(NEIGHBOURS_PER_DIM ·
    n))``, all when :data:`NEIGHBOURS_PER_DIM` is ``0``)."""
    shape = MAP if shape is None else shape
    r, n = C.shape
    q = H0.shape[0]
    m = D.shape[1]
    if neighbours is None:
        neighbours = max(2, round(NEIGHBOURS_PER_DIM * n)) if NEIGHBOURS_PER_DIM else 0
    K = neighbours
    mask = _multiplier_support(H0, C, K)
    pi, pj = np.nonzero(mask)  # multiplier variables Λ_{pi, pj}
    n_lam = len(pi)
    if shape == "scale":
        basis = np.eye(n).reshape(1, -1)
    elif shape == "diagonal":
        basis = np.stack([np.outer(e, e).reshape(-1) for e in np.eye(n)])
    else:
        basis = np.eye(n * n)
    k = basis.shape[0]
    # variable layout: Λ (masked) | μ (k: M = Σ μ_j basis_j) | y (n) | Γ (m·n) | β (m)
    i_M = n_lam
    i_y = i_M + k
    i_G = i_y + n
    i_beta = i_G + m * n
    n_var = i_beta + m
    # equality rows (i, c) ↦ i·n + c:  Σ_j Λ_ij H0_jc − (C M)_ic − Σ_l D_il Γ_lc = 0
    rows = [np.repeat(pi * n, n) + np.tile(np.arange(n), n_lam)]
    cols = [np.repeat(np.arange(n_lam), n)]
    vals = [H0[pj].reshape(-1)]
    CM = np.kron(C, np.eye(n))  # (r·n, k): (C M)_ic = CM[i·n + c] · μ
    if shape != "full":  # basis = I for a full map
        CM = CM @ basis.T
    ri, ci = np.nonzero(CM)
    rows.append(ri)
    cols.append(i_M + ci)
    vals.append(-CM[ri, ci])
    Di, Dl = np.nonzero(D)
    for c in range(n):
        rows.append(Di * n + c)
        cols.append(i_G + Dl * n + c)
        vals.append(-D[Di, Dl])
    # inequality rows r·n + i:  Σ_j Λ_ij h0_j + C_i·y + D_i·β ≤ d_i − margin
    rows.append(r * n + pi)
    cols.append(np.arange(n_lam))
    vals.append(h0[pj])
    Ci, Cc = np.nonzero(C)
    rows.append(r * n + Ci)
    cols.append(i_y + Cc)
    vals.append(C[Ci, Cc])
    rows.append(r * n + Di)
    cols.append(i_beta + Dl)
    vals.append(D[Di, Dl])
    M = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(r * n + r, n_var))
    rhs = d - MARGIN * (1.0 + np.abs(d))
    row_lo = np.concatenate([np.zeros(r * n), np.full(r, -np.inf)])
    row_hi = np.concatenate([np.zeros(r * n), rhs])
    lo = np.full(n_var, -np.inf)
    hi = np.full(n_var, np.inf)
    lo[:n_lam] = 0.0
    lo[i_M:i_y], hi[i_M:i_y] = -MAX_SCALE, MAX_SCALE
    if shape != "full":
        lo[i_M:i_y] = 0.0
    cost = np.zeros(n_var)
    cost[i_M:i_y] = -basis @ np.eye(n).reshape(-1)  # trace
    res = solve_sparse_lp(cost, M, row_lo, row_hi, lo, hi, presolve=False, scale=False,
                          dantzig=True, time_limit=TIME_LIMIT)
    if not res.ok:  # unscaled is faster but fails more often at 10+ states: once scaled,
        # with presolve and HiGHS' default pricing
        res = solve_sparse_lp(cost, M, row_lo, row_hi, lo, hi, time_limit=TIME_LIMIT)
    if not res.ok:
        return None
    x = res.x
    Lam = np.zeros((r, q))
    Lam[pi, pj] = np.maximum(x[:n_lam], 0.0)
    Mmap = (basis.T @ x[i_M:i_y]).reshape(n, n)
    return (Mmap, x[i_y:i_G], x[i_G:i_beta].reshape(m, n), x[i_beta:], Lam)


def _largest_scale_by_cuts(H0: np.ndarray, h0: np.ndarray, C: np.ndarray, D: np.ndarray,
                           d: np.ndarray, z_centre: np.ndarray, rounds: int = MAX_ROUNDS):
    """The LP of :func:`_largest_scale` for a diagonal ``M = diag(s)``, by cutting planes
    instead of multipliers: the master LP over ``(s, y, Γ, β)`` (``2n + mn + m`` variables)
    asks the containment only at finitely many points ``z`` of ``Q₀`` per row; each round
    adds, for every row ``i``, the maximiser over ``Q₀`` of the row's current direction
    ``C_i diag(s) + D_i Γ`` (warm-started LPs) when it violates the row. When no row is
    violated, the multipliers of those maximisations are ``Λ`` (row by row) for the check of
    :func:`_certified`. ``None`` if the rounds run out or an LP fails."""
    r, n = C.shape
    m = D.shape[1]
    if MAP == "diagonal":
        entries = [(k, k) for k in range(n)]
    elif MAP == "lower":
        entries = [(k, k) for k in range(n)] + [(j, k) for j in range(n) for k in range(j)]
    else:
        entries = [(k, k) for k in range(n)] + [(j, k) for j in range(n) for k in range(n)
                                                if j != k]
    el = np.array([e[0] for e in entries])
    ek = np.array([e[1] for e in entries])
    p_M = len(entries)  # the first n are the diagonal
    # variable layout: M entries (p_M) | y (n) | Γ (m·n, row-major) | β (m)
    # … | t (n): t_k ≤ log M_kk by tangents, the objective Σ t_k (= log det M for a
    # diagonal or triangular M: the volume)
    i_y = p_M
    i_G, i_beta = i_y + n, i_y + n + m * n
    i_t = i_beta + m
    n_var = i_t + (n if OBJECTIVE == "volume" else 0)
    rhs = d - MARGIN * (1.0 + np.abs(d))
    tight = d - 0.5 * MARGIN * (1.0 + np.abs(d))  # separation: a violation beyond half the margin
    eye = np.eye(n)
    start = [z_centre]
    for e in np.vstack([eye, -eye]):
        res = solve_lp(-e, H0, h0)
        if not res.ok:
            return None
        start.append(res.x)
    points = [np.array(start)] * r  # per row: the points of Q0 asked so far

    def cut_rows(i: int, Z: np.ndarray) -> np.ndarray:
        """Rows of ``(C_i diag(s) + D_i Γ) z + C_i y + D_i β ≤ rhs_i`` for the points ``Z``."""
        k = len(Z)
        out = np.zeros((k, n_var))
        out[:, :p_M] = C[i][el][None, :] * Z[:, ek]
        out[:, i_y:i_G] = C[i]
        out[:, i_G:i_beta] = (D[i][:, None, None] * Z[None, :, :]).transpose(1, 0, 2).reshape(k, -1)
        out[:, i_beta:i_t] = D[i]
        return out

    extra = n_var - i_t
    bounds_lo = np.concatenate([np.zeros(n), np.full(p_M - n, -MAX_SCALE), np.full(n, -np.inf),
                                np.full(m * n, -MAX_SCALE), np.full(m, -np.inf),
                                np.full(extra, -np.inf)])
    bounds_hi = np.concatenate([np.full(p_M, MAX_SCALE), np.full(n, np.inf),
                                np.full(m * n, MAX_SCALE), np.full(m, np.inf),
                                np.full(extra, np.inf)])
    cost = np.zeros(n_var)
    if extra:
        cost[i_t:] = -1.0
        master = IncrementalLP(cost, bounds_lo, bounds_hi)
        for a in TANGENTS:  # t_k − s_k / a ≤ log a − 1
            rows = np.zeros((n, n_var))
            rows[np.arange(n), np.arange(n)] = -1.0 / a
            rows[np.arange(n), i_t + np.arange(n)] = 1.0
            master.add_rows(rows, np.full(n, np.log(a) - 1.0))
    else:
        cost[:n] = -1.0
        master = IncrementalLP(cost, bounds_lo, bounds_hi)
    for i in range(r):
        master.add_rows(cut_rows(i, points[i]), np.full(len(points[i]), rhs[i]))
    for _ in range(rounds):
        res = master.solve()
        if not res.ok:
            return None
        Mmap = np.zeros((n, n))
        Mmap[el, ek] = res.x[:p_M]
        y = res.x[i_y:i_G]
        G = res.x[i_G:i_beta].reshape(m, n)
        beta = res.x[i_beta:i_t]
        Wd = C @ Mmap + D @ G  # directions (C M + D Γ)_i
        values, Z, duals, ok = maximize_many_with_duals(H0, h0, Wd)
        if not ok:
            return None
        violated = values + C @ y + D @ beta > tight
        if not violated.any():
            return Mmap, y, G, beta, _polish(duals, H0, Wd)
        for i in np.flatnonzero(violated):
            master.add_rows(cut_rows(i, Z[i][None]), rhs[i:i + 1])
    return None


def _polish(Lam: np.ndarray, H0: np.ndarray, Wd: np.ndarray) -> np.ndarray:
    """The multipliers re-solved on their support: ``Λ_i`` with ``Λ_i H₀ = w_i`` to rounding
    (least squares over the rows where the solver's ``Λ_i`` is positive), kept only where the
    result is nonnegative and closer; the solver's own duals are exact only to ~1e-7."""
    out = Lam.copy()
    for i, w in enumerate(Wd):
        support = np.flatnonzero(Lam[i] > 1e-12)
        if len(support) == 0:
            continue
        sol, *_ = np.linalg.lstsq(H0[support].T, w, rcond=None)
        if np.all(sol >= 0.0):
            trial = np.zeros_like(Lam[i])
            trial[support] = sol
            if np.abs(trial @ H0 - w).max() < np.abs(Lam[i] @ H0 - w).max():
                out[i] = trial
    return out


def _certified(H0, h0, C, D, d, Mmap, y, G, beta, Lam, box) -> bool:
    """The a-posteriori check of the module docstring: for every ``z ∈ Q₀``,
    ``C (y + M z) + D (Γ z + β) ≤ d``, from ``Λ`` and the box ``(lower, upper)`` of ``Q₀``
    (:func:`_box`)."""
    lhs = _certificate_bound(H0, h0, C, D, Mmap, y, G, beta, Lam, box)
    return bool(np.all(lhs <= d))


def _certificate_bound(H0, h0, C, D, Mmap, y, G, beta, Lam, box) -> np.ndarray:
    """Per row, an upper bound on ``max_{z ∈ Q₀} C (y + M z) + D (Γ z + β)`` from ``Λ``:
    ``Λ h₀ + max_{box} (−R z) + C y + D β`` with ``R = Λ H₀ − C M − D Γ`` (``Λ`` clipped at
    ``0``, ``box = (lower, upper) ⊇ Q₀``); ``+inf`` when the box is not finite."""
    lower, upper = box
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        return np.full(C.shape[0], np.inf)
    Lam = np.maximum(Lam, 0.0)
    R = Lam @ H0 - C @ Mmap - D @ G
    # max over the box of −R z (the row is (λC + DΓ) z = Λ H0 z − R z)
    worst = np.maximum(-R * lower, -R * upper).sum(axis=1)
    return Lam @ h0 + worst + C @ y + D @ beta


def _box(P: HPolytope) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of ``P``, outer: each side a weak-duality bound from DAQP's multipliers
    (:func:`stmpc.geometry.dense_lp.box_bounds`), HiGHS' optimum where that does not certify,
    padded by a relative 1e-6; ``±inf`` where both fail (then nothing is certified)."""
    n = P.dim
    values, ok = dense_lp.box_bounds(P.A, P.b)
    if not ok.all():
        rest = np.flatnonzero(~ok)
        eye = np.eye(n)
        found, statuses = maximize_many(P.A, P.b, np.vstack([eye, -eye])[rest])
        found[np.array([st != "optimal" for st in statuses])] = np.inf
        values[rest] = found
    upper, lower = values[:n], -values[n:]
    pad = 1e-6 * (1.0 + np.maximum(np.abs(lower), np.abs(upper)))
    return lower - pad, upper + pad
