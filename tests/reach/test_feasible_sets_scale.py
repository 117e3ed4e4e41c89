"""The size knobs of the feasible-set recursion (inner reduction of pre-images, member limit)
and the product route, checked by rollouts of the sets' own one-step controller (DESIGN.md §6):
a state the approximated sets call safe never leads to a violation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import cont2discrete
from test_feasible_sets import _rollouts_from_the_sets, _sample_in

from stmpc.io.scenario_file import scenario_from_dict
from stmpc.reach.feasible_sets import compute_feasible_sets


def _mass_chain(horizon: int = 8):
    """Two masses joined by springs and dampers (one force each), ZOH with dt = 0.5."""
    Ac = np.array([[0, 1, 0, 0], [-0.5, -0.2, 0.25, 0.1], [0, 0, 0, 1], [0.25, 0.1, -0.25, -0.1]])
    Bc = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], dtype=float)
    A, B, *_ = cont2discrete((Ac, Bc, np.eye(4), np.zeros((4, 2))), 0.5)
    return scenario_from_dict({
        "name": "chain",
        "system": {"states": ["p1", "v1", "p2", "v2"], "inputs": ["u1", "u2"],
                   "A": A.tolist(), "B": B.tolist(), "x0": [0.0] * 4},
        "sets": {"X": {"lower": [-2, -3, -2, -3], "upper": [8, 3, 8, 3]},
                 "U": {"lower": [-1.5, -1.5], "upper": [1.5, 1.5]},
                 "W": {"lower": [-0.02] * 4, "upper": [0.02] * 4}},
        "task": {"horizon": horizon, "cost": "quadratic",
                 "spec": f"F[0,{horizon - 2}] (p1 in [1,3] & p2 in [1,3]) & "
                         f"G[0,{horizon}] (p1 in [-1,6] & p2 in [-1,6])"},
    })


@pytest.fixture(scope="module")
def chain():
    return _mass_chain()


@pytest.fixture(scope="module")
def chain_sets(chain):
    sets = compute_feasible_sets(chain, max_rows=16, inner_route=False)
    assert sets.stats["reduced"] > 0  # the inner reduction is exercised
    return sets


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_reduced_coupled_sets_are_inner(chain, chain_sets, model):
    checked = _rollouts_from_the_sets(chain, chain_sets, (0, 3, 6), 8, model,
                                      np.random.default_rng(21))
    assert checked >= 3


@pytest.fixture(scope="module")
def short_exact():
    return compute_feasible_sets(_mass_chain(4), max_rows=0, inner_route=False)


def test_reduced_sets_lie_inside_the_exact_ones_where_both_are_cheap(short_exact):
    reduced = compute_feasible_sets(_mass_chain(4), max_rows=10, inner_route=False)
    rng = np.random.default_rng(2)
    for key, members in reduced.members.items():
        for x in _sample_in(list(members), 30, rng):
            assert short_exact.contains(*key, x, margin=-1e-7)  # outward by rounding only


def test_inner_route_sets_lie_inside_the_exact_ones(short_exact):
    inner = compute_feasible_sets(_mass_chain(4))
    assert inner.stats["inner_route"] == 1.0
    rng = np.random.default_rng(3)
    checked = 0
    for key, members in inner.members.items():
        assert short_exact.get(*key), key  # nothing where the exact set is empty
        for x in _sample_in(list(members), 30, rng):
            assert short_exact.contains(*key, x, margin=-1e-7)
            checked += 1
    assert checked >= 100


def test_the_set_check_catches_an_outer_set(short_exact):
    """Members enlarged by 5% about their Chebyshev centres are not inside the exact sets:
    the check above can fail."""
    from stmpc.geometry import ops
    from stmpc.geometry.polytope import HPolytope

    rng = np.random.default_rng(4)
    outside = 0
    for key, members in short_exact.members.items():
        grown = []
        for p in members:
            c, _ = ops.chebyshev_ball(p)
            grown.append(HPolytope(p.A, p.b + 0.05 * (p.b - p.A @ c)))
        for x in _sample_in(grown, 30, rng):
            outside += not short_exact.contains(*key, x, margin=-1e-7)
    assert outside > 0


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_member_limit_is_inner(planar, model):
    sets = compute_feasible_sets(planar, max_members=2)
    assert max(len(m) for m in sets.members.values()) <= 2
    _rollouts_from_the_sets(planar, sets, (0, 7), 5, model, np.random.default_rng(22))
