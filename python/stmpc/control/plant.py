"""Plants the controller drives, and disturbance sequences drawn from ``W`` (DESIGN.md §4).

A :class:`Plant` is anything with ``reset`` and ``step``: :class:`LinearPlant` (the model with a
disturbance model), :class:`CallablePlant` (a user function, e.g. a nonlinear simulator) and
:class:`ReplayPlant` (recorded disturbances). The controller never simulates: it takes
measurements and returns inputs (:mod:`stmpc.control.closed_loop`); the loop joining the two is
:func:`stmpc.control.simulate.simulate`.

Disturbance models:

``uniform``: i.i.d. uniform on ``W`` (per component for a box, rejection sampling from the
bounding box otherwise). ``vertex``: i.i.d. uniform over the vertices of ``W`` (each component
``±`` its half-width for a box: the worst case for drift). ``zero``: the centre of ``W``'s
bounding box (the origin for a symmetric ``W``). Randomness only through the ``Generator``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from stmpc.errors import StmpcError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.problem.enums import DISTURBANCE_MODELS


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


# --------------------------------------------------------------------------- plants
class Plant(Protocol):
    """What :func:`stmpc.control.simulate.simulate` drives: a process that takes inputs.

    ``reset(x0, rng)`` starts a run at ``x0`` (randomness only through ``rng``) and returns the
    state; ``step(t, x, u)`` applies ``u`` at instant ``t`` from state ``x`` and returns the
    state at ``t + 1``; ``disturbance(t)`` is the effective disturbance of step ``t``
    (``x_{t+1} − A x_t − B u_t`` for the model's ``A``, ``B``), recorded in the run's result.
    A plant may be the model, a nonlinear simulator or a recording.
    """

    def reset(self, x0: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...

    def step(self, t: int, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...


class LinearPlant:
    """The model ``x_{t+1} = A x_t + B u_t + w_t`` with ``w_t = scale · ŵ_t + bias``.

    ``ŵ_t`` is drawn from ``W`` by ``disturbance`` (:data:`DISTURBANCE_MODELS`), the whole
    sequence at :meth:`reset` from the run's generator, so a run depends only on its seed.
    ``scale > 1`` or a nonzero ``bias`` take the plant off the model (DESIGN.md §3.4).
    """

    def __init__(self, system, W: HPolytope, disturbance: str = "uniform", *,
                 horizon: int, scale: float = 1.0, bias: np.ndarray | None = None):
        if disturbance not in DISTURBANCE_MODELS:
            raise StmpcError(f"unknown disturbance model {disturbance!r}; choose one of "
                             f"{', '.join(DISTURBANCE_MODELS)}")
        self.system, self.W, self.model = system, W, disturbance
        self.horizon, self.scale = int(horizon), float(scale)
        self.bias = None if bias is None else np.asarray(bias, dtype=float)
        self.disturbances = np.zeros((self.horizon, system.n))

    def reset(self, x0: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Draw the run's disturbance sequence and start at ``x0``."""
        w = self.scale * sample_disturbances(self.W, self.model, self.horizon, rng)
        self.disturbances = w if self.bias is None else w + self.bias
        return np.asarray(x0, dtype=float)

    def step(self, t: int, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``A x + B u + w_t``."""
        return self.system.step(x, u, self.disturbances[t])

    def disturbance(self, t: int) -> np.ndarray:
        """``w_t`` of the current run."""
        return self.disturbances[t]


class ReplayPlant(LinearPlant):
    """The model driven by a recorded disturbance sequence ``(T, n)`` (e.g. a run's
    ``disturbances``), the same for every seed."""

    def __init__(self, system, disturbances: np.ndarray):
        recorded = np.asarray(disturbances, dtype=float)
        if recorded.ndim != 2 or recorded.shape[1] != system.n:
            raise StmpcError(f"recorded disturbances must have shape (T, {system.n}), "
                             f"got {recorded.shape}")
        self.system, self.horizon = system, recorded.shape[0]
        self.disturbances = recorded

    def reset(self, x0: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Start at ``x0`` (the recording is replayed as it is)."""
        return np.asarray(x0, dtype=float)


class CallablePlant:
    """A plant given as a function ``f(t, x, u, rng) -> x_next`` (e.g. a nonlinear simulator).

    ``system`` (optional) is the model the controller uses; with it, the effective disturbance
    ``x_{t+1} − A x_t − B u_t`` of each step is recorded, else zeros.
    """

    def __init__(self, f: Callable[[int, np.ndarray, np.ndarray, np.random.Generator],
                                   np.ndarray], system=None):
        self.f, self.system = f, system
        self._rng = np.random.default_rng(0)
        self._effective: dict[int, np.ndarray] = {}

    def reset(self, x0: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Start at ``x0``; ``rng`` is handed to every call of ``f``."""
        self._rng, self._effective = rng, {}
        return np.asarray(x0, dtype=float)

    def step(self, t: int, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``f(t, x, u, rng)``, checked to be a finite state of the right shape."""
        nxt = np.asarray(self.f(t, np.array(x), np.array(u), self._rng), dtype=float)
        if nxt.shape != np.shape(x) or not np.all(np.isfinite(nxt)):
            raise StmpcError(f"plant returned {nxt!r} at t = {t}: expected a finite state of "
                             f"shape {np.shape(x)}")
        if self.system is not None:
            self._effective[t] = nxt - self.system.step(x, u)
        return nxt

    def disturbance(self, t: int) -> np.ndarray:
        """The effective disturbance of step ``t`` (zeros without a model)."""
        return self._effective.get(t, np.zeros(0))
