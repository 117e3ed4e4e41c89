"""Exact vertex/facet conversion in rational arithmetic (DESIGN.md §3.1, §3.9).

The reference, and the fallback, for :mod:`stmpc.geometry.cdd_adapter`: the installed pycddlib
(pycddlib-standalone) computes in floating point only, so the double description method is
implemented here once more, on Python integers. Every float is a dyadic rational, so a float
input is converted *without rounding*; the generators that come out are exact for the input
as given and are rounded to the nearest float only at the end.

The method (Motzkin et al.'s double description, as in cdd): the polyhedron
``P = {x : A x ≤ b}`` is homogenised to the cone ``C = {(t, x) : t b − A x ≥ 0, t ≥ 0}``;
starting from the simplicial cone of ``n + 1`` linearly independent rows, one row ``h`` at a
time is added, keeping the rays with ``h·r ≥ 0`` and adding ``(h·p) q − (h·q) p`` for every
pair of *adjacent* rays ``p``, ``q`` on opposite sides (combinatorial adjacency test: no third
ray is tight on every row both are tight on). Rays with ``t > 0`` are the vertices of ``P``,
rays with ``t = 0`` its extreme recession directions; a rank below ``n + 1`` leaves a lineality
space (lines). The same routine gives the facets of a hull (the extreme rays of the dual cone
``{(β, −α) : β − α·v ≥ 0}``).

Cost grows with the number of intermediate rays; it is meant for the rare inputs on which the
floating-point conversion fails its checks, and for tests.
"""

from __future__ import annotations

from fractions import Fraction
from math import gcd

import numpy as np


def _integer_rows(M: np.ndarray) -> list[list[int]]:
    """The rows of the float matrix ``M``, each scaled by a positive power of two to integers
    (exact: a float is ``m · 2^e``)."""
    out = []
    for row in M:
        fr = [Fraction(float(v)) for v in row]
        den = 1
        for f in fr:
            den = den * f.denominator // gcd(den, f.denominator)
        ints = [int(f * den) for f in fr]
        g = 0
        for v in ints:
            g = gcd(g, v)
        out.append([v // g for v in ints] if g > 1 else ints)
    return out


def _normalise(r: list[int]) -> list[int]:
    g = 0
    for v in r:
        g = gcd(g, v)
    return [v // g for v in r] if g > 1 else r


def _dot(h: list[int], r: list[int]) -> int:
    return sum(x * y for x, y in zip(h, r, strict=True))


def _independent_rows(H: list[list[int]]) -> tuple[list[int], list[list[Fraction]]]:
    """``(basis, null)``: indices of a maximal set of linearly independent rows, and a basis
    of the null space ``{r : H r = 0}`` (Fraction elimination)."""
    d = len(H[0])
    pivots: list[tuple[int, list[Fraction]]] = []  # (pivot column, reduced row)
    basis: list[int] = []
    for i, row in enumerate(H):
        v = [Fraction(x) for x in row]
        for col, p in pivots:
            if v[col]:
                f = v[col] / p[col]
                v = [a - f * c for a, c in zip(v, p, strict=True)]
        col = next((j for j, x in enumerate(v) if x), None)
        if col is None:
            continue
        pivots.append((col, v))
        basis.append(i)
        if len(basis) == d:
            break
    # null space from the reduced echelon form of the basis rows
    R = [[Fraction(x) for x in H[i]] for i in basis]
    pivcols: list[int] = []
    r = 0
    for c in range(d):
        piv = next((k for k in range(r, len(R)) if R[k][c]), None)
        if piv is None:
            continue
        R[r], R[piv] = R[piv], R[r]
        R[r] = [x / R[r][c] for x in R[r]]
        for k in range(len(R)):
            if k != r and R[k][c]:
                f = R[k][c]
                R[k] = [a - f * b for a, b in zip(R[k], R[r], strict=True)]
        pivcols.append(c)
        r += 1
    free = [c for c in range(d) if c not in pivcols]
    null = []
    for fc in free:
        v = [Fraction(0)] * d
        v[fc] = Fraction(1)
        for k, pc in enumerate(pivcols):
            v[pc] = -R[k][fc]
        null.append(v)
    return basis, null


def _to_int(v: list[Fraction]) -> list[int]:
    den = 1
    for f in v:
        den = den * f.denominator // gcd(den, f.denominator)
    return _normalise([int(f * den) for f in v])


def extreme_rays(H: list[list[int]]) -> tuple[list[list[int]], list[list[int]]]:
    """``(rays, lines)`` of the cone ``{r : H r ≥ 0}`` (integer rows, exact).

    ``lines`` spans the lineality space ``{r : H r = 0}``; ``rays`` are the extreme rays of the
    pointed part, in the orthogonal-free sense of cdd (each tight on a maximal row set).
    """
    d = len(H[0])
    basis, null = _independent_rows(H)
    lines = [_to_int(v) for v in null]
    if not basis:
        return [], lines
    # Work modulo the lineality space: add its directions as equalities (rows ±ℓ) so that the
    # cone is pointed; the rays found then live in the orthogonal complement.
    rows = [H[i] for i in basis]
    for ell in lines:
        rows.append(ell)
        rows.append([-x for x in ell])
    sq_basis, _ = _independent_rows(rows)
    M = [[Fraction(x) for x in rows[i]] for i in sq_basis]
    k = len(M)
    if k != d:  # cannot happen: basis rows plus the null-space basis span R^d
        raise ArithmeticError("exact double description: rank bookkeeping failed")
    inv = _inverse(M)
    # initial rays: columns of M⁻¹ belonging to the rows of H (the ± ℓ rows stay tight)
    rays: list[list[int]] = []
    zeros: list[int] = []
    tight_rows_of_basis = [rows_index for rows_index in sq_basis]
    m_basis = len(basis)
    processed = set()
    for j, ri in enumerate(tight_rows_of_basis):
        if ri >= m_basis:
            continue
        col = [inv[i][j] for i in range(d)]
        rays.append(_to_int(col))
    processed.update(basis[ri] for ri in tight_rows_of_basis if ri < m_basis)
    order = [i for i in range(len(H)) if i not in processed]
    done = sorted(processed)
    # zero sets over the processed rows, as bit masks over row indices of H
    for r in rays:
        z = 0
        for i in done:
            if _dot(H[i], r) == 0:
                z |= 1 << i
        zeros.append(z)
    need = d - 2 - len(lines)  # a pair of adjacent rays shares at least this many tight rows
    for i in order:
        h = H[i]
        vals = [_dot(h, r) for r in rays]
        pos = [j for j, v in enumerate(vals) if v > 0]
        neg = [j for j, v in enumerate(vals) if v < 0]
        zer = [j for j, v in enumerate(vals) if v == 0]
        bit = 1 << i
        new_rays = [rays[j] for j in pos] + [rays[j] for j in zer]
        new_zeros = [zeros[j] for j in pos] + [zeros[j] | bit for j in zer]
        if neg:
            for p in pos:
                zp = zeros[p]
                for q in neg:
                    common = zp & zeros[q]
                    if common.bit_count() < need:
                        continue
                    if any(o != p and o != q and (zeros[o] & common) == common
                           for o in range(len(rays))):
                        continue
                    vp, vq = vals[p], vals[q]
                    r = _normalise([vp * a - vq * c for a, c in zip(rays[q], rays[p],
                                                                    strict=True)])
                    new_rays.append(r)
                    new_zeros.append(common | bit)
        rays, zeros = new_rays, new_zeros
    return rays, lines


def _inverse(M: list[list[Fraction]]) -> list[list[Fraction]]:
    n = len(M)
    aug = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(M)]
    for c in range(n):
        piv = next(k for k in range(c, n) if aug[k][c])
        aug[c], aug[piv] = aug[piv], aug[c]
        p = aug[c][c]
        aug[c] = [x / p for x in aug[c]]
        for k in range(n):
            if k != c and aug[k][c]:
                f = aug[k][c]
                aug[k] = [a - f * b for a, b in zip(aug[k], aug[c], strict=True)]
    return [row[n:] for row in aug]


def h_to_v(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact generators of ``{x : A x ≤ b}``: ``(points, rays, lines)`` as in
    :func:`stmpc.geometry.cdd_adapter.h_to_v`, rounded to floats at the end."""
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(-1)
    n = A.shape[1]
    M = np.vstack([np.hstack([b.reshape(-1, 1), -A]), np.eye(1, n + 1)])  # last: t ≥ 0
    rays, lines = extreme_rays(_integer_rows(M))
    points = [[Fraction(x, r[0]) for x in r[1:]] for r in rays if r[0] > 0]
    recession = [r[1:] for r in rays if r[0] == 0]
    line_dirs = [ell[1:] for ell in lines]
    if not points:
        z = np.zeros((0, n))
        return z, z.copy(), z.copy()
    return (np.array([[float(x) for x in p] for p in points]).reshape(-1, n),
            _float_dirs(recession, n), _float_dirs(line_dirs, n))


def _float_dirs(dirs: list[list[int]], n: int) -> np.ndarray:
    out = []
    for r in dirs:
        top = max(abs(x) for x in r)
        if top:
            out.append([float(Fraction(x, top)) for x in r])
    return np.array(out, dtype=float).reshape(-1, n)


def v_to_h(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``(A, b)`` with ``conv(points) = {x : A x ≤ b}`` (equalities as opposite pairs)."""
    V = np.asarray(points, dtype=float)
    k, n = V.shape
    G = np.hstack([np.ones((k, 1)), V])
    rays, lines = extreme_rays(_integer_rows(G))
    rows: list[tuple[list[int], int]] = []
    for y in rays:  # y·(1, v) ≥ 0  ⇔  −y[1:]·v ≤ y[0]
        rows.append(([-x for x in y[1:]], y[0]))
    for ell in lines:  # y·(1, v) = 0 for every point: two opposite rows
        rows.append(([-x for x in ell[1:]], ell[0]))
        rows.append((list(ell[1:]), -ell[0]))
    A_out, b_out = [], []
    for a, beta in rows:
        top = max(abs(x) for x in a)
        if top == 0:
            continue  # 0 ≤ beta: trivial (beta ≥ 0 since the points satisfy it)
        A_out.append([float(Fraction(x, top)) for x in a])
        b_out.append(float(Fraction(beta, top)))
    return np.array(A_out, dtype=float).reshape(-1, n), np.array(b_out, dtype=float)
