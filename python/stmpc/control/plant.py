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

``adversarial`` depends on the closed loop, so it is not sampled in advance
(:class:`AdversarialPlant`): at each step the plant picks the vertex of ``W`` that puts the
next state least deep inside the next feasible set (the depth of :func:`stmpc.tolerances.depth`,
largest over the set's members), breaking ties (depths within ``ADVERSARIAL_TIE``) by the
lowest robustness of the task on the states so far, that successor and the plan's nominal
continuation from it (:func:`adversarial_disturbance`). Deterministic: it uses no randomness.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from stmpc.errors import StmpcError
from stmpc.geometry import ops
from stmpc.geometry.polytope import HPolytope
from stmpc.problem.enums import DISTURBANCE_MODELS
from stmpc.semantics.robustness import task_robustness_batch

ADVERSARIAL_TIE = 1e-9
"""Depths closer than this count as a tie for the adversarial model."""


def sample_disturbances(W: HPolytope, model: str, steps: int, rng: np.random.Generator
                        ) -> np.ndarray:
    """``steps`` disturbances from ``W`` under ``model``; shape ``(steps, n)``."""
    if model not in DISTURBANCE_MODELS:
        raise StmpcError(f"unknown disturbance model {model!r}; choose one of "
                         f"{', '.join(DISTURBANCE_MODELS)}")
    if model == "adversarial":
        raise StmpcError("adversarial disturbances depend on the closed loop; they are chosen "
                         "step by step (AdversarialPlant), not sampled in advance")
    n = W.dim
    box = ops.box_bounds(W)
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
    box = ops.box_bounds(W)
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


class AdversarialPlant:
    """The model with the ``adversarial`` disturbance (module docstring): at each step the
    vertex of ``W`` (times ``scale``, plus ``bias``) least deep in the next feasible set of the
    plant's own remaining set, ties by the lowest robustness of the nominal continuation.

    It reads the controller it plays against (its feasible sets and current plan):
    :func:`stmpc.control.simulate.simulate` hands it over through :meth:`bind`.
    """

    def __init__(self, scenario, *, scale: float = 1.0, bias: np.ndarray | None = None):
        self.scenario, self.system = scenario, scenario.system
        self.form = scenario.normal_form
        self.candidates = float(scale) * disturbance_vertices(scenario.W)
        if bias is not None:
            self.candidates = self.candidates + np.asarray(bias, dtype=float)
        self.controller = None
        self.disturbances = np.zeros((self.form.horizon, self.system.n))
        self._states: list[np.ndarray] = []
        self._indices = self.form.all_indices

    def bind(self, controller) -> None:
        """Play against ``controller`` (a
        :class:`~stmpc.control.closed_loop.SelfTriggeredController`)."""
        self.controller = controller

    def reset(self, x0: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Start at ``x0`` with the whole task pending (``rng`` is not used)."""
        x0 = np.asarray(x0, dtype=float)
        self._states, self._indices = [x0], self.form.all_indices
        self.disturbances = np.zeros((self.form.horizon, self.system.n))
        return x0

    def step(self, t: int, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``A x + B u + w_t`` with the adversarial ``w_t``."""
        system, ctl = self.system, self.controller
        nominal = system.A @ x + system.B @ np.asarray(u, dtype=float).reshape(-1)
        nxt = self.form.update(self._indices, x, t)
        robust = getattr(ctl, "robust", None)
        rest = ctl.planned_after(t) if ctl is not None else np.zeros((0, system.m))
        past = np.array(self._states)

        def depth_of(ws: np.ndarray) -> np.ndarray:
            if robust is None:
                return np.zeros(len(ws))
            return robust.depths(t + 1, nominal + ws, nxt)

        def robustness_of(ws: np.ndarray) -> np.ndarray:
            paths = [nominal + ws]  # (j, n) per instant, w = 0 after this step
            for v in rest:
                paths.append(paths[-1] @ system.A.T + system.B @ v)
            future = np.stack(paths, axis=1)
            whole = np.concatenate([np.broadcast_to(past, (len(ws),) + past.shape), future],
                                   axis=1)
            return task_robustness_batch(self.scenario.task, whole)

        w = adversarial_disturbance(self.candidates, depth_of, robustness_of)
        self.disturbances[t] = w
        self._indices = nxt
        state = nominal + w
        self._states.append(state)
        return state

    def disturbance(self, t: int) -> np.ndarray:
        """``w_t`` of the current run."""
        return self.disturbances[t]
