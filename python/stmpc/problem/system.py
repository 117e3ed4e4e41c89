"""Linear discrete-time dynamics ``x_{t+1} = A x_t + B u_t + w_t`` (paper eq. (1), DESIGN.md §1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class LinearSystem:
    """``x_{t+1} = A x_t + B u_t + w_t``; ``A`` is ``(n, n)``, ``B`` is ``(n, m)``.

    ``state_names`` / ``input_names`` are the names a task uses; when left out they are
    ``x1..xn`` and ``u1..um``.
    """

    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "A", np.atleast_2d(np.asarray(self.A, dtype=float)))
        object.__setattr__(self, "B", np.atleast_2d(np.asarray(self.B, dtype=float)))
        if not self.state_names:
            object.__setattr__(self, "state_names",
                               tuple(f"x{i + 1}" for i in range(self.A.shape[0])))
        if not self.input_names:
            object.__setattr__(self, "input_names",
                               tuple(f"u{j + 1}" for j in range(self.B.shape[1])))
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "input_names", tuple(self.input_names))
        n, m = len(self.state_names), len(self.input_names)
        if self.A.shape != (n, n):
            raise ValueError(f"A must be {n}x{n} for states {self.state_names}, got {self.A.shape}")
        if self.B.shape != (n, m):
            raise ValueError(f"B must be {n}x{m}, got {self.B.shape}")

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.B.shape[1]

    def step(self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """One step ``A x + B u (+ w)``."""
        nxt = self.A @ x + self.B @ np.asarray(u, dtype=float).reshape(-1)
        return nxt if w is None else nxt + w

    def prediction_matrices(self, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """``(Φ, Γ)`` with ``x_{t+k} = Φ_k x_t + Γ_k u_{t:t+steps−1}`` for ``k = 1..steps``.

        ``Φ`` has shape ``(steps, n, n)`` (``Φ_k = A^k``) and ``Γ`` shape ``(steps, n, steps·m)``
        (block ``j`` of row ``k`` is ``A^{k−1−j} B`` for ``j < k``, zero otherwise).
        """
        n, m = self.n, self.m
        phi = np.empty((steps, n, n))
        gamma = np.zeros((steps, n, steps * m))
        power = np.eye(n)
        for k in range(steps):
            # x_{k+1} = A x_k + B u_k
            prev_gamma = gamma[k - 1] if k > 0 else np.zeros((n, steps * m))
            gamma[k] = self.A @ prev_gamma
            gamma[k][:, k * m : (k + 1) * m] = self.B
            power = self.A @ power
            phi[k] = power
        return phi, gamma

    def simulate(self, x0: np.ndarray, inputs: np.ndarray, disturbances: np.ndarray | None = None
                 ) -> np.ndarray:
        """States ``x_0 … x_K`` (shape ``(K+1, n)``) under inputs ``(K, m)`` and disturbances."""
        inputs = np.asarray(inputs, dtype=float).reshape(-1, self.m)
        states = [np.asarray(x0, dtype=float)]
        for k, u in enumerate(inputs):
            w = None if disturbances is None else disturbances[k]
            states.append(self.step(states[-1], u, w))
        return np.array(states)


def discretise(A_c: np.ndarray, B_c: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of ``ẋ = A_c x + B_c u`` with sampling time ``dt``.

    With the input held constant over each step,
    ``A = e^{A_c dt}`` and ``B = (∫_0^dt e^{A_c s} ds) B_c``, both read off the matrix
    exponential of the augmented matrix ``[[A_c, B_c], [0, 0]] dt`` (:func:`scipy.linalg.expm`;
    what :func:`scipy.signal.cont2discrete` computes with ``method="zoh"``, bit for bit,
    without importing :mod:`scipy.signal`, which takes seconds). The double integrator
    ``A_c = [[0, 1], [0, 0]]``, ``B_c = [[0], [1]]`` gives ``A = [[1, dt], [0, 1]]``,
    ``B = [[dt²/2], [dt]]``. The disturbance ``w_t`` of the discrete model (paper eq. (1)) is
    not discretised: ``W`` is the set of per-step disturbances of the result.

    Raises ``ValueError`` unless ``A_c`` is square, ``B_c`` has as many rows, and ``dt`` is a
    positive finite number.
    """
    from scipy.linalg import expm

    A_c = np.atleast_2d(np.asarray(A_c, dtype=float))
    B_c = np.asarray(B_c, dtype=float)
    if B_c.ndim == 1:
        B_c = B_c.reshape(-1, 1)
    n = A_c.shape[0]
    if A_c.shape != (n, n):
        raise ValueError(f"A_c must be square, got shape {A_c.shape}")
    if B_c.ndim != 2 or B_c.shape[0] != n:
        raise ValueError(f"B_c must have {n} rows, got shape {B_c.shape}")
    if not (isinstance(dt, (int, float, np.floating)) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive finite number, got {dt!r}")
    m = B_c.shape[1]
    augmented = np.vstack([np.hstack([A_c, B_c]), np.zeros((m, n + m))])
    exponential = expm(float(dt) * augmented)[:n, :]
    return np.array(exponential[:, :n]), np.array(exponential[:, n:])
