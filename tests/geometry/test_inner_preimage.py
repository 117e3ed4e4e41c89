"""The inner robust pre-image (one containment LP, no vertex enumeration): its points lie in
the exact pre-image and in the lifted set, and the checks used here catch an outer set."""

from __future__ import annotations

import numpy as np
import pytest

from chain_models import mass_chain
from stmpc.geometry import inner_preimage, ops
from stmpc.geometry.lp import solve_lp
from stmpc.geometry.polytope import HPolytope


def _target(n: int, rng) -> HPolytope:
    """A box cut by two random half-spaces through its inside."""
    lo, hi = np.where(np.arange(n) % 2 == 0, 1.0, -2.0), np.where(np.arange(n) % 2 == 0, 3.0, 2.0)
    box = HPolytope.box(lo, hi)
    a = rng.normal(size=(2, n))
    centre = (lo + hi) / 2
    offsets = a @ centre + 0.4 * np.linalg.norm(a, axis=1)
    return HPolytope(np.vstack([box.A, a]), np.concatenate([box.b, offsets]))


def _sample(P: HPolytope, k: int, rng) -> np.ndarray:
    """``k`` points of ``P`` by hit-and-run from its Chebyshev centre."""
    A, b, _ = ops.unit_rows(P)
    x, r = ops.chebyshev_ball(P)
    assert r > 0
    out = []
    for _ in range(k):
        for _ in range(5):
            d = rng.normal(size=P.dim)
            d /= np.linalg.norm(d)
            speed, slack = A @ d, b - A @ x
            with np.errstate(divide="ignore"):
                up = np.min(np.where(speed > 1e-12, slack / speed, np.inf))
                down = np.max(np.where(speed < -1e-12, slack / speed, -np.inf))
            x = x + rng.uniform(down, up) * d
        out.append(x.copy())
    # boundary points: maximisers of random directions
    for _ in range(k):
        d = rng.normal(size=P.dim)
        res = solve_lp(-d, A, b)
        out.append(res.x)
    return np.array(out)


def _in_lifted(x: np.ndarray, S: HPolytope, A, B, U: HPolytope, W: HPolytope) -> bool:
    """Whether some ``u ∈ U`` has ``A x + B u ∈ S ⊖ W`` (an LP over ``u``; 1e-7 slack)."""
    T = ops.pontryagin_difference(S, W)
    AT, bT, _ = ops.unit_rows(T)
    res = solve_lp(np.zeros(B.shape[1]), np.vstack([AT @ B, U.A]),
                   np.concatenate([bT - AT @ A @ x + 1e-7, U.b + 1e-7]))
    return res.ok


@pytest.fixture(scope="module")
def case():
    rng = np.random.default_rng(5)
    A, B = mass_chain(2)
    U = HPolytope.box(-1.5 * np.ones(2), 1.5 * np.ones(2))
    W = HPolytope.box(-0.02 * np.ones(4), 0.02 * np.ones(4))
    S = _target(4, rng)
    return S, A, B, U, W


def test_inner_preimage_lies_in_the_exact_one(case):
    S, A, B, U, W = case
    inner = inner_preimage.preimage_inner(S, A, B, U, W)
    exact = ops.preimage_robust(S, A, B, U, W)
    assert inner.certified and ops.has_interior(inner.polytope)
    assert ops.is_subset(inner.polytope, exact, tol=1e-7)
    pts = _sample(inner.polytope, 200, np.random.default_rng(1))
    assert np.all(ops.contains_point(exact, pts, tol=1e-7))
    # not a trivial set: a sizeable part of the exact pre-image
    lo_i, hi_i = ops.bounding_box(inner.polytope)
    lo_e, hi_e = ops.bounding_box(exact)
    assert np.all(hi_i - lo_i >= 0.7 * (hi_e - lo_e))


def test_inner_preimage_points_have_an_input(case):
    S, A, B, U, W = case
    inner = inner_preimage.preimage_inner(S, A, B, U, W)
    pts = _sample(inner.polytope, 100, np.random.default_rng(2))
    assert all(_in_lifted(x, S, A, B, U, W) for x in pts)


def test_the_checks_catch_an_outer_set(case):
    """The exact pre-image enlarged by 3% about its centre is outer: both checks see it."""
    S, A, B, U, W = case
    exact = ops.preimage_robust(S, A, B, U, W)
    c, _ = ops.chebyshev_ball(exact)
    outer = HPolytope(exact.A, exact.b + 0.03 * (exact.b - exact.A @ c))
    assert not ops.is_subset(outer, exact, tol=1e-7)
    pts = _sample(outer, 200, np.random.default_rng(3))
    assert not np.all(ops.contains_point(exact, pts, tol=1e-7))
    assert not all(_in_lifted(x, S, A, B, U, W) for x in pts)


@pytest.mark.parametrize("d", [3, 4])
def test_inner_preimage_in_six_and_eight_states_has_inputs(d):
    rng = np.random.default_rng(d)
    A, B = mass_chain(d)
    n = 2 * d
    U = HPolytope.box(-1.5 * np.ones(d), 1.5 * np.ones(d))
    W = HPolytope.box(-0.02 * np.ones(n), 0.02 * np.ones(n))
    S = _target(n, rng)
    inner = inner_preimage.preimage_inner(S, A, B, U, W)
    assert inner.certified and ops.has_interior(inner.polytope)
    assert inner.polytope.n_constraints <= S.n_constraints
    pts = _sample(inner.polytope, 60, rng)
    assert all(_in_lifted(x, S, A, B, U, W) for x in pts)


def test_an_empty_target_gives_the_empty_set(case):
    _, A, B, U, W = case
    S = HPolytope.box(np.zeros(4), np.full(4, 0.01))  # thinner than W: S ⊖ W is empty
    inner = inner_preimage.preimage_inner(S, A, B, U, W)
    assert not ops.has_interior(inner.polytope)


@pytest.mark.parametrize("grow", [1e-5, 0.5])
def test_a_solution_off_by_the_tolerances_is_moved_toward_the_template(case, monkeypatch, grow):
    """A containment-LP answer whose map is too large (by ``grow``, a few solver tolerances or
    far off) fails the certificate; the blend with the shrunk template repairs it, and the
    result still lies in the lifted set (its points have an input)."""
    S, A, B, U, W = case
    real = inner_preimage._largest_scale
    repaired = []

    def too_large(*args, **kwargs):
        Mmap, y, G, beta, Lam = real(*args, **kwargs)
        return (1 + grow) * Mmap, y, (1 + grow) * G, beta, Lam

    def spy(found, *args):
        out = blend(found, *args)
        repaired.append((found[0], out[0]))
        return out

    blend = inner_preimage._toward_template
    monkeypatch.setattr(inner_preimage, "_largest_scale", too_large)
    monkeypatch.setattr(inner_preimage, "_toward_template", spy)
    inner = inner_preimage.preimage_inner(S, A, B, U, W)
    assert len(repaired) == 1  # the answer itself was rejected
    assert inner.certified
    off, fixed = repaired[0]
    assert not np.allclose(off, fixed)
    pts = _sample(inner.polytope, 100, np.random.default_rng(4))
    assert all(_in_lifted(x, S, A, B, U, W) for x in pts)
    honest = inner_preimage.preimage_inner(S, A, B, U, W)  # the blend loses little
    if grow < 1e-3:
        lo_r, hi_r = ops.bounding_box(inner.polytope)
        lo_h, hi_h = ops.bounding_box(honest.polytope)
        assert np.all(hi_r - lo_r >= 0.99 * (hi_h - lo_h))


def test_the_blend_keeps_a_wrong_answer_out_when_the_check_is_skipped(case, monkeypatch):
    """Without the certificate the too-large map would be accepted and the set would reach
    outside the lifted set: the sampled check sees it (so the test above can fail)."""
    S, A, B, U, W = case
    real = inner_preimage._largest_scale

    def too_large(*args, **kwargs):
        Mmap, y, G, beta, Lam = real(*args, **kwargs)
        return 1.5 * Mmap, y, 1.5 * G, beta, Lam

    monkeypatch.setattr(inner_preimage, "_largest_scale", too_large)
    monkeypatch.setattr(inner_preimage, "_certified", lambda *args: True)
    inner = inner_preimage.preimage_inner(S, A, B, U, W)
    pts = _sample(inner.polytope, 100, np.random.default_rng(4))
    assert not all(_in_lifted(x, S, A, B, U, W) for x in pts)


@pytest.mark.parametrize("n", [4, 8])
def test_the_certificate_box_contains_the_template(n):
    """The box the certificate bounds residuals on must be outer: it contains sampled points
    and maximisers of the template and is at most 1e-5 larger than HiGHS' box."""
    rng = np.random.default_rng(40 + n)
    S = _target(n, rng)
    lower, upper = inner_preimage._box(S)
    pts = _sample(S, 100, rng)
    assert np.all(pts >= lower) and np.all(pts <= upper)
    lo_ref, hi_ref = ops.bounding_box(S)
    assert np.all(lower <= lo_ref) and np.all(upper >= hi_ref)
    assert np.allclose(lower, lo_ref, atol=1e-5) and np.allclose(upper, hi_ref, atol=1e-5)
