"""The simulated plant: disturbance sequences drawn from ``W`` (DESIGN.md §4).

``uniform``: i.i.d. uniform on ``W`` (per component for a box, rejection sampling from the
bounding box otherwise). ``vertex``: i.i.d. uniform over the vertices of ``W`` (each component
``±`` its half-width for a box: the worst case for drift). ``zero``: the centre of ``W``'s
bounding box (the origin for a symmetric ``W``). Randomness only through the ``Generator``.
"""

from __future__ import annotations

import numpy as np

from stmpc.errors import StmpcError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope

DISTURBANCE_MODELS = ("uniform", "vertex", "zero")


def _as_box(W: HPolytope) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` when ``W`` is given exactly as an axis-aligned box, else ``None``."""
    n = W.dim
    if W.n_constraints != 2 * n:
        return None
    eye = np.eye(n)
    if np.allclose(W.A[:n], eye) and np.allclose(W.A[n:], -eye):
        return -W.b[n:], W.b[:n]
    return None


def sample_disturbances(W: HPolytope, model: str, steps: int, rng: np.random.Generator
                        ) -> np.ndarray:
    """``steps`` disturbances from ``W`` under ``model``; shape ``(steps, n)``."""
    if model not in DISTURBANCE_MODELS:
        raise StmpcError(f"unknown disturbance model {model!r}; choose one of "
                         f"{', '.join(DISTURBANCE_MODELS)}")
    n = W.dim
    box = _as_box(W)
    if model == "zero":
        lower, upper = box if box is not None else ops.bounding_box(W)
        centre = (lower + upper) / 2
        return np.tile(centre, (steps, 1))
    if model == "vertex":
        if box is not None:
            lower, upper = box
            pick = rng.integers(0, 2, size=(steps, n)).astype(bool)
            return np.where(pick, upper, lower)
        verts = ops.vertices(W)
        return verts[rng.integers(0, len(verts), size=steps)]
    if box is not None:
        lower, upper = box
        return lower + (upper - lower) * rng.random((steps, n))
    lower, upper = ops.bounding_box(W)
    out = np.empty((steps, n))
    filled = 0
    while filled < steps:
        draws = lower + (upper - lower) * rng.random((4 * (steps - filled) + 8, n))
        good = draws[W.contains(draws)]
        take = min(len(good), steps - filled)
        out[filled : filled + take] = good[:take]
        filled += take
    return out
