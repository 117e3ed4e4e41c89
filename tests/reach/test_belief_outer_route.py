"""The outer belief route (``reach/belief.py``, ``geometry/lazy_sum.py``; DESIGN.md §3.1, §5a).

Beliefs above four states (or with a coupled block of more than three) are held by their exact
support function and tested on template outer polytopes. These tests check the direction
(every realised state of sampled disturbance sequences — W's vertices and uniform points —
lies in a predicted piece with its remaining set, on a coupled 6-state chain and 8 stacked
double integrators), the tightness (template offsets are the exact support values of the
exact belief), the exactness of the single-member containment, and the routing rule.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from chain_models import mass_chain
from stmpc.control.plant import sample_disturbances
from stmpc.geometry import ops
from stmpc.geometry.lazy_sum import Disturbance, LazySum
from stmpc.geometry.polytope import HPolytope
from stmpc.io.scenario_file import load_scenario, scenario_from_dict
from stmpc.reach.backends import make_backend
from stmpc.reach.belief import Piece, belief_route, predict
from stmpc.reach.task_geometry import TaskGeometry
from stmpc.reach.trigger import lazy_covered

ROOT = Path(__file__).resolve().parents[2]


def _chain_scenario(n: int, coupled: bool, w: float = 0.05) -> object:
    """n/2 masses (coupled chain) or n/2 double integrators; F on a box of positions, G."""
    d = n // 2
    if coupled:
        A, B = mass_chain(d)
    else:
        A = np.kron(np.eye(d), [[1.0, 0.5], [0.0, 1.0]])
        B = np.kron(np.eye(d), [[0.125], [0.5]])
    names = [f"{kind}{i + 1}" for i in range(d) for kind in ("p", "v")]
    box = " & ".join(f"{p} in [1,3]" for p in names[0::2])
    stay = " & ".join(f"{p} in [-1,11]" for p in names[0::2])
    return scenario_from_dict({
        "name": f"chain-{n}",
        "system": {"states": names, "inputs": [f"u{i + 1}" for i in range(d)],
                   "A": np.asarray(A).tolist(), "B": np.asarray(B).tolist(), "x0": [0.0] * n},
        "sets": {"X": {"lower": [-2.0] * n, "upper": [12.0] * n},
                 "U": {"lower": [-1.5] * d, "upper": [1.5] * d},
                 "W": {"lower": [-w] * n, "upper": [w] * n}},
        "task": {"horizon": 10, "spec": f"F[0,6] ({box}) & G[0,10] ({stay})",
                 "cost": "quadratic"},
        "controller": {"K": 0.05, "T_max": 5},
    }, f"<chain {n}>")


def _realised_in_pieces(scenario, x, inputs, n_sequences, model, seed, route="outer"):
    """Predict from ``x`` with ``inputs`` on ``route`` and check every sampled realisation."""
    form, system, W = scenario.normal_form, scenario.system, scenario.W
    backend = make_backend("python", system.A, system.B, W)
    geometry = TaskGeometry(form)
    rng = np.random.default_rng(seed)
    belief = (Piece.observed(x, form.all_indices),)
    states = np.tile(x, (n_sequences, 1))
    truth = [form.all_indices] * n_sequences
    history = []
    for k, u in enumerate(inputs):
        belief = predict(belief, k, u, backend, geometry, W, system.B, system.A)
        assert all((p.lazy is not None) == (route == "outer") for p in belief)
        w = sample_disturbances(W, model, n_sequences, rng)
        truth = [form.update(truth[r], states[r], k) for r in range(n_sequences)]
        states = states @ system.A.T + u @ system.B.T + w
        covered = np.zeros(n_sequences, dtype=bool)
        for piece in belief:
            same = np.array([truth[r] == piece.indices for r in range(n_sequences)])
            covered |= piece.polytope.contains(states, tol=1e-7) & same
        assert covered.all(), f"step {k + 1}: {int((~covered).sum())} states outside the belief"
        history.append(belief)
    return history


@pytest.fixture(autouse=True)
def _outer_route(monkeypatch):
    monkeypatch.setenv("STMPC_BELIEF_ROUTE", "outer")


@pytest.mark.parametrize("model", ["vertex", "uniform"])
def test_coupled_six_state_beliefs_contain_every_realised_state(model):
    scenario = _chain_scenario(6, coupled=True)
    # drifting right across the lower face of the target box [1, 3]³: the pieces split
    inputs = np.array([[0.2, 0.2, 0.2]] * 2 + [[0.0, 0.0, 0.0]] * 4)
    x = np.array([0.9, 0.2] * 3)
    history = _realised_in_pieces(scenario, x, inputs, 3000, model, seed=11)
    assert any(len({p.indices for p in b}) == 2 for b in history), "no split was exercised"


@pytest.mark.parametrize("model", ["vertex", "uniform"])
def test_decoupled_eight_state_beliefs_contain_every_realised_state(model):
    scenario = _chain_scenario(8, coupled=False, w=0.1)
    inputs = np.array([[0.2] * 4] * 2 + [[0.0] * 4] * 3)
    x = np.array([0.9, 0.2] * 4)
    history = _realised_in_pieces(scenario, x, inputs, 3000, model, seed=12)
    assert any(len({p.indices for p in b}) == 2 for b in history), "no split was exercised"


@pytest.mark.slow
@pytest.mark.parametrize("n", [6, 8, 10, 12])
@pytest.mark.parametrize("coupled", [True, False])
def test_outer_beliefs_contain_every_realised_state_slow(n, coupled):
    scenario = _chain_scenario(n, coupled=coupled)
    d = n // 2
    inputs = np.array([[0.2] * d] * 2 + [[0.0] * d] * 5)
    x = np.array([0.9, 0.2] * d)
    for model, seed in (("vertex", 21), ("uniform", 22)):
        _realised_in_pieces(scenario, x, inputs, 20_000, model, seed=seed)


def test_template_offsets_are_the_exact_support_values():
    # 4-state coupled chain, a non-box W with cached vertices and a box W: the lazy support
    # agrees with the exact belief A³x + … ⊕ W ⊕ AW ⊕ A²W built by exact Minkowski sums.
    A, B = mass_chain(2)
    rng = np.random.default_rng(5)
    box = HPolytope.box(-0.05 * np.ones(4), 0.05 * np.ones(4))
    V = rng.uniform(-0.05, 0.05, size=(12, 4))
    hull = ops.with_vertices(ops.from_vertices(V))
    x, u = rng.normal(size=4), np.array([0.3, -0.2])
    D = rng.normal(size=(40, 4))
    for W in (box, hull):
        lazy, exact = LazySum.point(x), HPolytope.box(x, x)
        for _ in range(3):
            lazy = lazy.step(A, B @ u, Disturbance.of(W))
            exact = ops.minkowski_sum(ops.affine_map(exact, A, B @ u), W)
        np.testing.assert_allclose(lazy.support(D), ops.support(exact, D), atol=1e-9)
        outer = lazy.template(D)
        assert np.all(outer.contains(ops.vertices(exact), tol=1e-12))


def test_cut_parts_keep_the_exact_support_of_their_base():
    # A base polytope mapped and summed: the support through the LP equals the exact sum's.
    A, B = mass_chain(2)
    W = HPolytope.box(-0.05 * np.ones(4), 0.05 * np.ones(4))
    Q = ops.with_vertices(HPolytope(np.vstack([np.eye(4), -np.eye(4), np.ones((1, 4))]),
                                    np.r_[np.ones(4), np.ones(4), 1.0]))
    bare = HPolytope(Q.A, Q.b)  # no vertices: the LP path
    lazy = LazySum.of_polytope(bare).step(A, np.zeros(4), Disturbance.of(W))
    lazy = lazy.step(A, B @ np.array([1.0, 0.0]), Disturbance.of(W))
    exact = ops.minkowski_sum(ops.affine_map(ops.minkowski_sum(ops.affine_map(Q, A), W), A,
                                             B @ np.array([1.0, 0.0])), W)
    D = np.random.default_rng(6).normal(size=(25, 4))
    np.testing.assert_allclose(lazy.support(D), ops.support(exact, D), atol=1e-8)


def _three_step_zonotope() -> tuple[np.ndarray, HPolytope, LazySum]:
    """``(A, W, L)``: the 6-state chain, a box ``W`` and the belief three steps from the
    origin with zero inputs (a 6-D zonotope)."""
    A, _ = mass_chain(3)
    W = HPolytope.box(-0.1 * np.ones(6), 0.1 * np.ones(6))
    lazy = LazySum.point(np.zeros(6))
    for _ in range(3):
        lazy = lazy.step(A, np.zeros(6), Disturbance.of(W))
    return A, W, lazy


def test_single_member_containment_is_exact():
    A, W, lazy = _three_step_zonotope()
    h = lazy.support(np.vstack([np.eye(6), -np.eye(6)]))
    # the tight bounding box contains it; pushing any one face in by 1e-6 does not
    tight = HPolytope(np.vstack([np.eye(6), -np.eye(6)]), h)
    assert lazy.inside(tight)
    for i in range(12):
        b = h.copy()
        b[i] -= 1e-6
        assert not lazy.inside(HPolytope(tight.A, b))
    # beyond a facet exactly when the lowest point along its normal is above the offset
    lo = -h[6]  # min of x1 over the set
    assert lazy.beyond_any(HPolytope(np.eye(6)[:1], np.array([lo - 1e-6])))
    assert not lazy.beyond_any(HPolytope(np.eye(6)[:1], np.array([lo + 1e-6])))
    # with a base (the LP path) the same answers
    based = LazySum.of_polytope(HPolytope.box(-np.ones(6), np.ones(6))).step(
        A, np.zeros(6), Disturbance.of(W))
    hb = based.support(tight.A)
    assert based.inside(HPolytope(tight.A, hb + 1e-9))
    assert not based.inside(HPolytope(tight.A, hb - np.r_[1e-6, np.zeros(11)]))


def test_the_route_rule(monkeypatch):
    monkeypatch.delenv("STMPC_BELIEF_ROUTE")
    for name, route in (("drone", "exact"), ("planar", "exact"),
                        ("double_integrator_3d", "outer")):
        s = load_scenario(ROOT / "scenarios" / f"{name}.toml")
        assert belief_route(s.system.A, s.system.B, s.W) == route, name
    for path in sorted((ROOT / "tests" / "data" / "guarantee").glob("*.toml")):
        s = load_scenario(path)
        if s.system.n <= 3:
            assert belief_route(s.system.A, s.system.B, s.W) == "exact", path.name
    W4 = HPolytope.box(-np.ones(4), np.ones(4))
    assert belief_route(*mass_chain(2), W4) == "outer"  # one coupled block of 4 states
    monkeypatch.setenv("STMPC_BELIEF_ROUTE", "exact")
    assert belief_route(*mass_chain(3), HPolytope.box(-np.ones(6), np.ones(6))) == "exact"
    monkeypatch.setenv("STMPC_BELIEF_ROUTE", "sideways")
    with pytest.raises(Exception, match="STMPC_BELIEF_ROUTE"):
        belief_route(*mass_chain(2), W4)


def test_exact_route_unchanged_on_the_drone(monkeypatch):
    monkeypatch.delenv("STMPC_BELIEF_ROUTE")
    drone = load_scenario(ROOT / "scenarios" / "drone.toml")
    history = _realised_in_pieces(drone, drone.x0, np.array([[2.0], [1.0], [0.5]]), 200,
                                  "vertex", seed=3, route="exact")
    assert all(p.lazy is None for b in history for p in b)


def test_union_cover_of_a_lazy_piece():
    # A 6-D zonotope straddling x1 = 0: in neither half-box alone, in their union; with a gap
    # between the halves it is not covered (the support-point probe finds a point in the gap).
    A, W, lazy = _three_step_zonotope()
    eye = np.vstack([np.eye(6), -np.eye(6)])
    piece = Piece(lazy.template(eye), frozenset(), None, lazy)
    backend = make_backend("python", A, np.zeros((6, 1)), W)
    big = 5.0 * np.ones(6)

    def half(lo1, hi1):
        lo, hi = -big.copy(), big.copy()
        lo[0], hi[0] = lo1, hi1
        return HPolytope.box(lo, hi)

    assert not any(lazy.inside(Q) for Q in (half(-5, 0), half(0, 5)))
    assert lazy_covered(piece, [half(-5, 0), half(0, 5)], backend)
    assert not lazy_covered(piece, [half(-5, -0.01), half(0.01, 5)], backend)
    assert not lazy_covered(piece, [half(-5, 0)], backend)
