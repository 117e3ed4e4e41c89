"""Cost functions ``J`` of Problem 1 (paper §III), pluggable (DESIGN.md §4; docs/DESIGN.md, cost).

The default is ``Σ_k u_kᵀ R u_k`` with ``R = I`` (``Σ ||u_k||²``, DESIGN.md §4). The quadratic
cost may also weigh the states (:class:`QuadraticInputCost`)::

    J = Σ_{k=t}^{T−1} u_kᵀ R u_k + Σ_{k=t+1}^{T} (x_k − r_k)ᵀ Q (x_k − r_k)
        + (x_T − r_T)ᵀ P (x_T − r_T)

over a plan from the observed instant ``t`` (the observed ``x_t`` is fixed, so it carries no
weight), with ``P`` the terminal weight and ``r_k`` the reference (one vector for every instant,
or one row per instant ``0..T``). Every plan of Problem 1 ends at the task's horizon ``T``, so
the terminal weight is on ``x_T``: the last predicted state of every plan and the last state of
a run. A closed-loop run's cost is the same ``J`` from ``t = 0`` on the realised trajectory.
A cost object says whether it is a convex quadratic (then the fast structured solver can be
used) and evaluates itself on an input sequence and, for the state terms, its states.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class QuadraticInputCost:
    """``J`` of the module docstring: ``R`` ``(m, m)`` symmetric positive definite, ``Q`` and
    ``terminal`` (``P``) ``(n, n)`` symmetric positive semidefinite, ``reference`` ``(n,)`` (a
    constant ``r``) or ``(T+1, n)`` (``r_k`` per instant ``k = 0..T``).

    ``R = None`` means the identity (``Σ ||u_k||²``); ``Q = None`` and ``terminal = None``
    mean no state term, ``reference = None`` the origin. With no state term the cost is
    ``Σ_k u_kᵀ R u_k`` exactly as evaluated before state costs existed.
    """

    R: np.ndarray | None = None
    Q: np.ndarray | None = None
    terminal: np.ndarray | None = None
    reference: np.ndarray | None = None
    kind: str = field(default="quadratic", init=False)

    @property
    def has_state_terms(self) -> bool:
        """Whether ``Q`` or the terminal weight is given (the cost then depends on the states)."""
        return self.Q is not None or self.terminal is not None

    def weight(self, m: int) -> np.ndarray:
        """``R`` as an ``(m, m)`` array."""
        return np.eye(m) if self.R is None else np.asarray(self.R, dtype=float)

    def state_weights(self, n: int, start: int, steps: int, final: bool = True
                      ) -> tuple[np.ndarray, np.ndarray]:
        """``(W, r)`` of the states ``x_{start+1} … x_{start+steps}``: ``W[j]`` ``(n, n)`` is
        ``Q`` (plus ``P`` at the last one when ``final``, i.e. it is ``x_T``) and ``r[j]``
        ``(n,)`` the reference at ``start + 1 + j``; shapes ``(steps, n, n)``, ``(steps, n)``."""
        Q = np.zeros((n, n)) if self.Q is None else np.asarray(self.Q, dtype=float)
        W = np.repeat(Q[None], steps, axis=0)
        if final and steps and self.terminal is not None:
            W[-1] = W[-1] + np.asarray(self.terminal, dtype=float)
        return W, self.reference_at(n, np.arange(start + 1, start + 1 + steps))

    def reference_at(self, n: int, instants: np.ndarray) -> np.ndarray:
        """The reference ``r_k`` at each instant of ``instants``, shape ``(len, n)``."""
        instants = np.asarray(instants, dtype=int)
        if self.reference is None:
            return np.zeros((instants.size, n))
        r = np.asarray(self.reference, dtype=float)
        if r.ndim == 1:
            return np.repeat(r[None], instants.size, axis=0)
        return r[instants]

    def evaluate(self, inputs: np.ndarray, states: np.ndarray | None = None, *,
                 start: int = 0, final: bool = True) -> float:
        """``J`` of ``inputs`` ``(k, m)`` applied from instant ``start``.

        ``states`` ``(k+1, n)`` are ``x_start … x_{start+k}`` (needed with state terms only;
        ``x_start`` carries no weight); ``final``: ``x_{start+k}`` is ``x_T`` (terminal
        weight applied). Raises :class:`ValueError` for state terms without states.
        """
        u = np.asarray(inputs, dtype=float)
        if u.size == 0:
            value = 0.0
        else:
            u = u.reshape(u.shape[0], -1)
            value = float(np.einsum("ki,ij,kj->", u, self.weight(u.shape[1]), u))
        if not self.has_state_terms:
            return value
        if states is None:
            raise ValueError("this cost weighs the states: evaluate(inputs, states) needs them")
        x = np.asarray(states, dtype=float)
        x = x.reshape(x.shape[0], -1)[1:]
        W, r = self.state_weights(x.shape[1], start, x.shape[0], final)
        e = x - r
        return value + float(np.einsum("ki,kij,kj->", e, W, e))


QuadraticCost = QuadraticInputCost
"""The quadratic cost (input and, optionally, state terms); the older name is kept."""


@dataclass(frozen=True, eq=False)
class L1InputCost:
    """``J = Σ_k Σ_j r_j |u_kj|`` with nonnegative weights ``r`` (``None``: all ones).

    No state terms: a state weight ``‖Q(x − r)‖₁`` is not supported (the loader rejects ``Q``,
    ``terminal`` and ``reference`` in an L1 cost)."""

    weights: np.ndarray | None = None
    kind: str = field(default="l1", init=False)

    @property
    def has_state_terms(self) -> bool:
        """Always ``False``: the L1 cost weighs the inputs only."""
        return False

    def weight(self, m: int) -> np.ndarray:
        """The weights ``r`` as an ``(m,)`` array."""
        return np.ones(m) if self.weights is None else np.asarray(self.weights, dtype=float)

    def evaluate(self, inputs: np.ndarray, states: np.ndarray | None = None, *,
                 start: int = 0, final: bool = True) -> float:
        """``Σ_k r·|u_k|`` for ``inputs`` of shape ``(k, m)`` (``states`` are not used)."""
        u = np.asarray(inputs, dtype=float)
        if u.size == 0:
            return 0.0
        u = u.reshape(u.shape[0], -1)
        return float((np.abs(u) * self.weight(u.shape[1])).sum())


Cost = QuadraticInputCost | L1InputCost


def cost_key(cost: Cost) -> list:
    """A JSON-friendly description of ``cost`` for result keys: ``[kind, weights]``, and for a
    quadratic cost with state terms ``[kind, R, Q, terminal, reference]`` (so costs without
    state terms keep the key they had before state costs existed)."""
    weight = cost.R if cost.kind == "quadratic" else cost.weights
    key = [cost.kind, None if weight is None else np.asarray(weight).tolist()]
    if cost.has_state_terms:
        key += [None if v is None else np.asarray(v, dtype=float).tolist()
                for v in (cost.Q, cost.terminal, cost.reference)]
    return key
