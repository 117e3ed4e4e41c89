"""The simulated plant: disturbance sequences drawn from ``W`` (DESIGN.md §4).

``uniform``: i.i.d. uniform on ``W`` (per component for a box, rejection sampling from the
bounding box otherwise). ``vertex``: i.i.d. uniform over the vertices of ``W`` (each component
``±`` its half-width for a box: the worst case for drift). ``zero``: the centre of ``W``'s
bounding box (the origin for a symmetric ``W``). Randomness only through the ``Generator``.

``adversarial`` depends on the closed loop, so it is not sampled in advance: at each step the
plant picks the vertex of ``W`` that puts the next state least deep inside the next feasible
set (the depth of :func:`stmpc.tolerances.depth`, largest over the set's members), breaking
ties (depths within ``ADVERSARIAL_TIE``) by the lowest robustness of the task on the states so
far, that successor and the plan's nominal continuation from it
(:func:`adversarial_disturbance`; the closed loop supplies both criteria). Deterministic: it
uses no randomness.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from stmpc.errors import StmpcError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope

DISTURBANCE_MODELS = ("uniform", "vertex", "zero", "adversarial")
ADVERSARIAL_TIE = 1e-9
"""Depths closer than this count as a tie for the adversarial model."""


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
    if model == "adversarial":
        raise StmpcError("adversarial disturbances depend on the closed loop; they are chosen "
                         "step by step (adversarial_disturbance), not sampled in advance")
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


def disturbance_vertices(W: HPolytope) -> np.ndarray:
    """The vertices of ``W``, shape ``(k, n)`` (the corners of a box without a vertex
    enumeration)."""
    box = _as_box(W)
    if box is not None:
        lower, upper = box
        n = W.dim
        picks = (np.arange(1 << n)[:, None] >> np.arange(n)) & 1
        return np.where(picks.astype(bool), upper, lower)
    return ops.vertices(W)


def adversarial_disturbance(candidates: np.ndarray,
                            depth_of: Callable[[np.ndarray], np.ndarray],
                            robustness_of: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """The candidate ``w`` (rows of ``candidates``, ``(k, n)``) of smallest depth; of those
    within ``ADVERSARIAL_TIE`` of the minimum, the one of smallest robustness (then the first).

    ``depth_of`` and ``robustness_of`` take a ``(j, n)`` array of candidates and return ``(j,)``.
    """
    candidates = np.asarray(candidates, dtype=float)
    depths = np.asarray(depth_of(candidates), dtype=float).reshape(-1)
    finite = np.where(np.isnan(depths), -np.inf, depths)
    low = float(np.min(finite))
    tied = np.flatnonzero((finite == low) | (np.isfinite(low) & (finite <= low + ADVERSARIAL_TIE)))
    if len(tied) == 1:
        return candidates[tied[0]].copy()
    scores = np.asarray(robustness_of(candidates[tied]), dtype=float).reshape(-1)
    return candidates[tied[int(np.argmin(scores))]].copy()
