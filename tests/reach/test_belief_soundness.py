"""Beliefs are outer approximations (DESIGN.md §6): every realised state of ≥ 10,000 sampled
disturbance sequences lies in a predicted piece with the matching remaining set."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.control.plant import sample_disturbances
from stmpc.reach.backends import make_backend
from stmpc.reach.belief import Piece, predict
from stmpc.reach.task_geometry import TaskGeometry


def _check_outer(scenario, t_s, x, indices, inputs, n_sequences, model, seed):
    form = scenario.normal_form
    system, W = scenario.system, scenario.W
    backend = make_backend("python", system.A, system.B, W)
    geometry = TaskGeometry(form)
    rng = np.random.default_rng(seed)
    steps = len(inputs)
    belief = (Piece.observed(x, indices),)
    states = np.tile(x, (n_sequences, 1))
    truth = [indices] * n_sequences
    for k in range(steps):
        t = t_s + k
        belief = predict(belief, t, inputs[k], backend, geometry, W, system.B, system.A)
        w = sample_disturbances(W, model, n_sequences, rng)
        truth = [form.update(truth[r], states[r], t) for r in range(n_sequences)]
        states = states @ system.A.T + inputs[k] @ system.B.T + w
        covered = np.zeros(n_sequences, dtype=bool)
        for piece in belief:
            inside = piece.polytope.contains(states, tol=1e-7)
            same = np.array([truth[r] == piece.indices for r in range(n_sequences)])
            covered |= inside & same
        assert covered.all(), (
            f"step {k + 1}: {int((~covered).sum())} realised states in no piece with their "
            f"remaining set"
        )
    return belief


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_drone_beliefs_contain_every_realised_state(drone, model):
    # From x0 with inputs that push z up through A1 (so the F sub-task splits the pieces).
    inputs = np.array([[2.0], [1.0], [0.5], [0.0], [-0.5], [-1.0], [-1.0], [0.0], [0.0], [0.0]])
    belief = _check_outer(drone, 0, drone.x0, drone.normal_form.all_indices, inputs, 10_000,
                          model, seed=1)
    assert len({p.indices for p in belief}) >= 1


def test_drone_beliefs_split_on_the_witness_region(drone):
    # From x = [11.5, 0.5] at t = 3 with u = 0: z is 11.75 ± 0.05 at t = 4 (outside A1) and
    # 12.0 ± 0.125 at t = 5, straddling the lower edge of A1 = [12, 14].
    x = np.array([11.5, 0.5])
    inputs = np.zeros((3, 1))
    belief = _check_outer(drone, 3, x, frozenset({0, 1, 2}), inputs, 10_000, "uniform", seed=2)
    assert {frozenset({1, 2}), frozenset({0, 1, 2})} <= {p.indices for p in belief}


@pytest.mark.parametrize("model", ["uniform", "vertex"])
def test_planar_beliefs_contain_every_realised_state(planar, model):
    rng = np.random.default_rng(3)
    inputs = np.clip(rng.uniform(-1.0, 1.0, size=(6, 2)) + 1.0, -1.5, 1.5)
    _check_outer(planar, 0, planar.x0, planar.normal_form.all_indices, inputs, 10_000, model,
                 seed=4)


def test_planar_beliefs_split_at_the_waypoint_edge(planar):
    # From p = (3, 3), v = (1, 1) at t = 1 with u = 0: p is (4, 4) ± 0.05 at t = 3, straddling
    # the corner of the waypoint box [4, 6]²; its complement is split into disjoint parts.
    x = np.array([3.0, 3.0, 1.0, 1.0])
    belief = _check_outer(planar, 1, x, planar.normal_form.all_indices, np.zeros((3, 2)),
                          10_000, "uniform", seed=5)
    indices = [p.indices for p in belief]
    assert len(set(indices)) == 2
    # The complement of the box is split into parts with disjoint interiors, so a piece is
    # never predicted twice: at most 3 parts (x < 4; x ≥ 4, y < 4; ...) straddle a corner.
    assert len(indices) <= 4


def test_a_flat_disturbance_set_keeps_every_realised_state(drone):
    # W acting on the altitude only: every predicted piece is a segment (no interior).
    from dataclasses import replace

    from stmpc.geometry.polytope import HPolytope

    flat = replace(drone, W=HPolytope.box([-0.05, 0.0], [0.05, 0.0]))
    x = np.array([11.5, 0.5])
    belief = _check_outer(flat, 3, x, frozenset({0, 1, 2}), np.zeros((3, 1)), 2_000, "uniform",
                          seed=6)
    assert belief, "a flat piece must not vanish when it is split"
