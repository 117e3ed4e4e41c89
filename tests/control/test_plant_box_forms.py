"""Disturbance sampling recognises a box however its rows are written (one box test,
:func:`stmpc.geometry.ops.box_bounds`): reordered and scaled rows give the same draws as
``HPolytope.box``."""

from __future__ import annotations

import numpy as np
import pytest

from stmpc.control.plant import disturbance_vertices, sample_disturbances
from stmpc.geometry.polytope import HPolytope

LOWER, UPPER = np.array([-0.1, -0.02]), np.array([0.05, 0.02])
SCRAMBLED = HPolytope(np.array([[0.0, -2.0], [4.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]),
                      np.array([0.04, 0.2, 0.02, 0.1]))


@pytest.mark.parametrize("model", ["uniform", "vertex", "zero"])
def test_a_scrambled_box_samples_like_the_box(model):
    a = sample_disturbances(HPolytope.box(LOWER, UPPER), model, 50, np.random.default_rng(4))
    b = sample_disturbances(SCRAMBLED, model, 50, np.random.default_rng(4))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)
    assert np.all(SCRAMBLED.contains(b, tol=1e-12))


def test_vertices_of_a_scrambled_box():
    corners = {tuple(v) for v in np.round(disturbance_vertices(SCRAMBLED), 12)}
    assert corners == {(x, y) for x in (-0.1, 0.05) for y in (-0.02, 0.02)}
