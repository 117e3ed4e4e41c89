"""The coupled mass chain used by the geometry and feasible-set tests (and, in its own copy,
by the ``coupled`` family of ``scripts/bench.py``): ``d`` masses joined by springs and
dampers, one force on each, zero-order hold."""

from __future__ import annotations

import numpy as np

from stmpc.problem.system import discretise


def mass_chain(d: int, dt: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of the chain with ``n = 2d`` states ``(p_1, v_1, …, p_d, v_d)``: spring 0.25
    and damper 0.1 between neighbours and from the first mass to the wall, the last mass free
    on its right."""
    n = 2 * d
    K = 2 * np.eye(d) - np.eye(d, k=1) - np.eye(d, k=-1)
    K[-1, -1] = 1.0
    Ac = np.zeros((n, n))
    Ac[0::2, 1::2] = np.eye(d)
    Ac[1::2, 0::2] = -0.25 * K
    Ac[1::2, 1::2] = -0.1 * K
    Bc = np.zeros((n, d))
    Bc[1::2, :] = np.eye(d)
    return discretise(Ac, Bc, dt)
