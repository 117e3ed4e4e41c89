"""Property tests: the cover test never answers "covered" when a sampled point is uncovered.

A random piece ``P`` (every family of ``property_families``, flat ones included) is tested
against random unions: members around ``P`` that leave gaps, and unions built to cover ``P``
(a box around ``P`` cut into cells by random hyperplanes, every cell a member, then some cells
removed). Points of ``P`` are sampled; one lying outside every member by more than ``1e-6``
must make ``is_covered`` answer ``False``, and a complete cell decomposition must be accepted
(so the test exercises both answers).
"""

from __future__ import annotations

import numpy as np
import pytest
from property_families import ALL

from stmpc.geometry import cover, ops
from stmpc.geometry.polytope import HPolytope

MARGIN = 1e-6


def _samples(rng: np.random.Generator, P: HPolytope, k: int = 400) -> np.ndarray:
    """Points of ``P``: random convex combinations of its vertices, plus the vertices."""
    V = ops.vertices(P)
    weights = rng.dirichlet(np.full(len(V), 0.3), size=k)
    return np.vstack([V, weights @ V])


def _uncovered(X: np.ndarray, members: list[HPolytope]) -> np.ndarray:
    """Which points of ``X`` lie outside every member by more than ``MARGIN``."""
    out = np.ones(len(X), dtype=bool)
    for Q in members:
        A, b, _ = ops.unit_rows(Q)
        out &= (X @ A.T - b).max(axis=1) > MARGIN
    return out


def _cells(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, cuts: int
           ) -> list[HPolytope]:
    """The box ``[lo, hi]`` cut by ``cuts`` random hyperplanes through it: up to 2^cuts cells."""
    n = lo.size
    cells = [HPolytope.box(lo, hi)]
    for _ in range(cuts):
        a = rng.normal(size=n)
        a /= np.linalg.norm(a)
        beta = float(a @ rng.uniform(lo, hi))
        nxt = []
        for C in cells:
            for sign in (1.0, -1.0):
                part = HPolytope(np.vstack([C.A, sign * a]), np.append(C.b, sign * beta))
                if ops.has_interior(part):
                    nxt.append(part)
        cells = nxt
    return cells


def check_cover(name: str, n: int, seed: int) -> None:
    rng = np.random.default_rng(5000 * n + seed)
    P, c, half = ALL[name](rng, n)
    lo, hi = ops.bounding_box(P)
    X = _samples(rng, P)
    cells = _cells(rng, lo - 0.1, hi + 0.1, cuts=3)
    assert cover.is_covered(P, cells)  # a complete decomposition covers P
    for trial in range(4):
        drop = rng.choice(len(cells), size=max(1, len(cells) // 4), replace=False)
        members = [C for k, C in enumerate(cells) if k not in set(drop)]
        if trial % 2:  # shrink the members a little: thin gaps between cells
            members = [HPolytope(Q.A, Q.b - 1e-4) for Q in members]
        answer = cover.is_covered(P, members)
        if _uncovered(X, members).any():
            assert answer is False
    # members around P leaving gaps: random balls of polytopes centred at sampled points
    members = []
    for x in X[rng.choice(len(X), size=6, replace=False)]:
        Q, _, _ = ALL["plain"](rng, n)
        shift = x - ops.chebyshev_ball(Q)[0]
        members.append(HPolytope(Q.A, Q.b + Q.A @ shift))
    if _uncovered(X, members).any():
        assert cover.is_covered(P, members) is False


CASES = [pytest.param(f, n, s, id=f"{f}-{n}d-{s}") for f in ALL for n in (2, 3) for s in (0, 1)]


@pytest.mark.parametrize(("name", "n", "seed"), CASES)
def test_cover_never_accepts_an_uncovered_sample(name, n, seed):
    check_cover(name, n, seed)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "n", "seed"), [
    pytest.param(f, n, s, id=f"{f}-{n}d-{s}") for f in ALL for n in (2, 3, 4) for s in range(2, 5)
    if not (f == "many_rows" and n > 3)])
def test_cover_never_accepts_an_uncovered_sample_many(name, n, seed):
    check_cover(name, n, seed)


def test_a_clip_without_its_vertices_does_not_break_the_cover_test(monkeypatch):
    real_clip = cover.clip

    def bare_clip(*args, **kwargs):  # what remove_redundancy returned after spurious rays
        R = real_clip(*args, **kwargs)
        return HPolytope(R.A, R.b)

    monkeypatch.setattr(cover, "clip", bare_clip)
    P = HPolytope.box(np.zeros(3), np.ones(3))
    halves = [HPolytope.box(-np.ones(3), [0.5, 2, 2]), HPolytope.box([0.5, -1, -1], 2 * np.ones(3))]
    assert cover.is_covered(P, halves)
    assert not cover.is_covered(P, halves[:1] + [HPolytope.box([0.6, -1, -1], 2 * np.ones(3))])


def test_a_flat_remainder_is_no_gap():
    """Near-parallel rows: subtracting the cells left a flat piece (5 vertices on a plane in
    3-D, measure zero) that used to read as "not covered"; a remainder must have interior."""
    check_cover("near_parallel", 3, 3)
    cube = HPolytope.box(np.zeros(3), np.ones(3))
    assert not ops.spans_space(ops.vertices(cube)[:, [0, 1]] @ np.eye(2, 3), 3, 1e-9)
    assert ops.spans_space(ops.vertices(cube), 3, 1e-9)
