"""Micro-benchmarks of the geometry core (``stmpc.geometry``): median µs per operation.

Measures the LP paths (HiGHS driven directly vs ``scipy.optimize.linprog``) on a 2-D and a 6-D
Chebyshev LP, the two projection routes (vertex enumeration + hull vs cdd block elimination +
canonicalisation) for n = 3 (2+1) and n = 6 (4+2), and every operation on drone-sized sets
(DESIGN.md §4: 2-D states, 1-D input, W a box). Times are CPU time of this process (the
machine is shared), median over batches. Speed is measured here, never in tests.

Example::

    python scripts/bench_geometry.py            # all sections
    python scripts/bench_geometry.py --repeats 9
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np
from scipy.optimize import linprog

from stmpc.geometry import cdd_adapter, cover, ops
from stmpc.geometry.lp import solve_lp
from stmpc.geometry.polytope import HPolytope

CLOCK = time.process_time  # CPU time of this process: robust to other jobs on a shared machine


def median_us(fn: Callable[[], object], repeats: int, inner: int | None = None) -> float:
    """Median over ``repeats`` batches of the mean CPU time per call, in µs (after a warm call)."""
    fn()
    if inner is None:  # aim at ~20 ms per batch
        t0 = CLOCK()
        fn()
        inner = max(1, int(0.02 / max(CLOCK() - t0, 1e-6)))
    batches = []
    for _ in range(repeats):
        t0 = CLOCK()
        for _ in range(inner):
            fn()
        batches.append((CLOCK() - t0) / inner * 1e6)
    return float(np.median(batches))


def random_polytope(rng: np.random.Generator, n: int, m: int) -> HPolytope:
    """``m`` random unit normals at offsets in [1, 1.6] plus the box [−2, 2]ⁿ."""
    N = rng.normal(size=(m, n))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    eye = np.eye(n)
    return HPolytope(np.vstack([N, eye, -eye]),
                     np.concatenate([rng.uniform(1.0, 1.6, m), np.full(2 * n, 2.0)]))


def chebyshev_lp(P: HPolytope) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(c, G, h)`` of the Chebyshev LP of ``P``: ``n + 1`` variables."""
    A = P.A / np.linalg.norm(P.A, axis=1, keepdims=True)
    b = P.b / np.linalg.norm(P.A, axis=1)
    c = np.zeros(P.dim + 1)
    c[-1] = -1.0
    return c, np.hstack([A, np.ones((len(b), 1))]), b


def section_lp(rng, repeats: int) -> None:
    print("LP (Chebyshev ball, µs per LP)")
    for n in (2, 6):
        c, G, h = chebyshev_lp(random_polytope(rng, n, 3 * n))
        ours = median_us(lambda c=c, G=G, h=h: solve_lp(c, G, h), repeats)
        ref = median_us(lambda c=c, G=G, h=h: linprog(c, A_ub=G, b_ub=h, bounds=(None, None),
                                                      method="highs"), repeats)
        print(f"  {n}-D ({n + 1} vars, {len(h)} rows): HiGHS direct {ours:7.1f}   "
              f"scipy linprog {ref:7.1f}   ratio {ref / ours:5.1f}x")


def lifted(rng, n: int, m: int, rows: int) -> HPolytope:
    """The lifted set {(x, u) : A_S (A x + B u) ≤ b_S, u ∈ [−1, 1]ᵐ} of a random system."""
    S = random_polytope(rng, n, rows)
    A = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    U = HPolytope.box(-np.ones(m), np.ones(m))
    return HPolytope(np.vstack([np.hstack([S.A @ A, S.A @ B]),
                                np.hstack([np.zeros((2 * m, n)), U.A])]),
                     np.concatenate([S.b, U.b]))


def section_project(rng, repeats: int) -> None:
    print("projection (µs, median over 5 random lifted sets): vertex route vs block elimination")
    for n, m, rows in ((2, 1, 6), (2, 1, 12), (4, 2, 8), (4, 2, 12)):
        tv, tb = [], []
        for _ in range(5):
            L = lifted(rng, n, m, rows)
            A, b, _ = ops.unit_rows(L)

            def by_vertices(A=A, b=b, n=n):
                pts, _, _ = cdd_adapter.h_to_v(A, b)
                return ops.from_vertices(pts[:, :n])

            def by_block(A=A, b=b, n=n):
                A2, b2 = cdd_adapter.eliminate(A, b, list(range(n, A.shape[1])))
                return cdd_adapter.canonical_h(A2, b2)

            tv.append(median_us(by_vertices, repeats))
            tb.append(median_us(by_block, repeats))
        v, k = float(np.median(tv)), float(np.median(tb))
        print(f"  n = {n + m} ({n}+{m}), {rows + 2 * m} rows: vertices {v:9.1f}   block {k:9.1f}"
              f"   block/vertices {k / v:5.2f}")


def section_ops(rng, repeats: int) -> None:
    print("operations on drone-sized sets (2-D, µs per call)")
    A = np.array([[1.0, 0.5], [0.0, 1.0]])
    B = np.array([[0.5], [1.0]])
    U = HPolytope.box([-2.5], [2.5])
    W = HPolytope.box([-0.05, -0.05], [0.05, 0.05])
    S = HPolytope.box([12.0, -5.0], [14.0, 5.0])
    P = random_polytope(rng, 2, 6)
    Pv = ops.with_vertices(P)
    Q = random_polytope(rng, 2, 6)
    Qv = ops.with_vertices(Q)
    piece = ops.minkowski_sum(ops.affine_map(Pv, A, np.array([0.1, 0.2])), W)
    members = [ops.with_vertices(HPolytope(R.A, R.b + R.A @ shift)) for R, shift in
               ((random_polytope(rng, 2, 6), s) for s in ([0.8, 0.0], [-0.8, 0.3], [0.0, -0.9],
                                                          [0.1, 0.9]))]
    unit = HPolytope.box([0.0, 0.0], [1.0, 1.0])
    three = [HPolytope.box([0, 0], [0.6, 1]), HPolytope.box([0.5, 0], [1, 0.6]),
             HPolytope.box([0.4, 0.5], [1, 1])]
    rows = [
        ("chebyshev_ball", lambda: ops.chebyshev_ball(P)),
        ("is_empty", lambda: ops.is_empty(P)),
        ("has_interior", lambda: ops.has_interior(P)),
        ("vertices (cdd)", lambda: ops.vertices(P)),
        ("from_vertices (Qhull)", lambda: ops.from_vertices(Pv.vertices)),
        ("remove_redundancy", lambda: ops.remove_redundancy(P)),
        ("support, 4 dirs (vertices cached)", lambda: ops.support(Pv, np.eye(2).repeat(2, 0))),
        ("support, 4 dirs (cdd)", lambda: ops.support(P, np.eye(2).repeat(2, 0))),
        ("bounding_box", lambda: ops.bounding_box(P)),
        ("is_subset (inner vertices cached)", lambda: ops.is_subset(Pv, Q)),
        ("is_subset (cdd)", lambda: ops.is_subset(P, Q)),
        ("affine_map (invertible, cached)", lambda: ops.affine_map(Pv, A, np.array([0.1, 0.2]))),
        ("minkowski_sum (cached ⊕ box W)", lambda: ops.minkowski_sum(Pv, W)),
        ("pred step: affine_map + minkowski_sum",
         lambda: ops.minkowski_sum(ops.affine_map(Pv, A, np.array([0.1, 0.2])), W)),
        ("pontryagin_difference (box W)", lambda: ops.pontryagin_difference(P, W)),
        ("intersection + has_interior", lambda: ops.has_interior(ops.intersection(P, Q))),
        ("project 3 -> 2", lambda: ops.project(lifted(np.random.default_rng(0), 2, 1, 6), 2)),
        ("preimage_robust (drone strip)", lambda: ops.preimage_robust(S, A, B, U, W)),
        ("difference (both cached)", lambda: cover.difference(Pv, Qv)),
        ("is_covered, 4 members, cached", lambda: cover.is_covered(piece, members)),
        ("is_covered, 1 member containing it", lambda: cover.is_covered(piece, [ops.with_vertices(
            HPolytope.box([-5, -5], [5, 5]))])),
        ("is_covered, joint cover by 3 boxes", lambda: cover.is_covered(unit, three)),
    ]
    print(f"  (is_covered answer for the 4-member case: {cover.is_covered(piece, members)})")
    for name, fn in rows:
        print(f"  {name:42s} {median_us(fn, repeats):9.1f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed batches per operation")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    print(f"cores: {os.cpu_count()}, repeats: {args.repeats}, seed: {args.seed}")
    section_lp(rng, args.repeats)
    section_project(rng, args.repeats)
    section_ops(rng, args.repeats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
