"""The feasible sets' own one-step controller (DESIGN.md §6).

At ``(t, I, x)`` with ``x ∈ 𝔛_t^I`` it picks ``u ∈ U`` with ``A x + B u ⊕ W ⊆ S`` for a member
``S`` of ``𝔛_{t+1}^{I'}``, ``I' = update_t(I, x)`` — the strategy that gives the sets their
closed-loop meaning. Among members it takes the one whose constraint leaves the largest
slack (the Chebyshev-style LP ``max s : H_S (A x + B u) + h_W(H_S) + s‖H_S‖ ≤ h_S, u ∈ U``).
"""

from __future__ import annotations

import numpy as np

from stmpc.geometry import ops
from stmpc.geometry.lp import solve_lp


def one_step_input(scenario, sets, t: int, indices: frozenset[int], x: np.ndarray
                   ) -> np.ndarray | None:
    """An input keeping every successor of ``x`` inside one member of ``𝔛_{t+1}^{I'}``.

    Returns ``None`` when no member admits one (then ``x`` was not robustly safe).
    """
    system, U, W = scenario.system, scenario.U, scenario.W
    nxt = scenario.normal_form.update(indices, x, t)
    best, best_slack = None, -np.inf
    m = system.m
    for S in sets.get(t + 1, nxt):
        shrunk = ops.pontryagin_difference(S, W)
        norms = np.linalg.norm(shrunk.A, axis=1)
        # variables (u, s): maximise s
        A_ub = np.vstack([
            np.hstack([shrunk.A @ system.B, norms[:, None]]),
            np.hstack([U.A, np.zeros((U.n_constraints, 1))]),
        ])
        b_ub = np.concatenate([shrunk.b - shrunk.A @ (system.A @ x), U.b])
        c = np.zeros(m + 1)
        c[-1] = -1.0
        bounds = [(None, None)] * m + [(None, 1.0)]
        result = solve_lp(c, A_ub, b_ub, bounds=bounds)
        if result.status == "optimal" and result.x[-1] >= -1e-9 and result.x[-1] > best_slack:
            best, best_slack = result.x[:m], result.x[-1]
    return best
