"""Independent checks of one closed-loop run for the guarantee property tests (DESIGN.md §3.7, §6).

Nothing here trusts the controller's own bookkeeping: the trajectory is replayed through the
dynamics, ``u ∈ U``, ``w ∈ W`` and ``x ∈ X`` are checked on the raw rows, the trigger gaps
against ``T_max``, and the robustness is recomputed by the direct evaluator of
``tests/semantics/stl_oracle.py`` (plain loops over the syntax tree, no :mod:`stmpc.semantics`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from stmpc.geometry import ops

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "semantics"))
from stl_oracle import direct_task  # noqa: E402

GUARANTEE_DATA = Path(__file__).resolve().parents[1] / "data" / "guarantee"

#: Events that must never occur on the model with the robust first step (DESIGN.md §3.3, §3.7).
FORBIDDEN = ("robust_step_infeasible", "robust_step_unavailable", "unsafe_first_step",
             "violation", "outside_belief", "measurement_dropped")

#: Rounding allowed when replaying the dynamics and testing W (vertices lie on its boundary).
REPLAY_TOL = 1e-9


def initial_states(scenario, sets, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``count`` initial states: the scenario's ``x0`` first, then random points of ``𝔛_0^𝓘``
    (a member at random, a point on the segment from its Chebyshev centre towards a random
    vertex, at most 90% of the way: inside the member by a tenth of its radius at least)."""
    members = sets.get(0, scenario.normal_form.all_indices)
    assert members, "x0 must lie in a nonempty feasible set"
    out = [np.asarray(scenario.x0, dtype=float)]
    prepared = []
    for S in members:
        centre, radius = ops.chebyshev_ball(S)
        if radius > 1e-6:
            prepared.append((centre, ops.vertices(S)))
    while len(out) < count:
        centre, V = prepared[rng.integers(len(prepared))]
        v = V[rng.integers(len(V))]
        out.append(centre + rng.uniform(0.0, 0.9) * (v - centre))
    return out


def check_run(scenario, settings, run, x0: np.ndarray) -> list[str]:
    """Every way ``run`` breaks the guarantee, as messages (empty when it holds)."""
    system, T = scenario.system, scenario.horizon
    problems = []
    states, inputs, w = run.states, run.inputs, run.disturbances
    if states.shape != (T + 1, system.n) or inputs.shape != (T, system.m):
        return [f"shapes {states.shape}, {inputs.shape}"]
    if not np.allclose(states[0], x0, atol=0, rtol=0):
        problems.append("the run does not start at x0")
    replay = states[:-1] @ system.A.T + inputs @ system.B.T + w
    if np.max(np.abs(replay - states[1:])) > REPLAY_TOL:
        problems.append("states do not follow x+ = A x + B u + w")
    if np.any(inputs @ scenario.U.A.T - scenario.U.b > REPLAY_TOL):
        problems.append("an input outside U")
    if np.any(w @ scenario.W.A.T - scenario.W.b > REPLAY_TOL):
        problems.append("a disturbance outside W")
    if np.any(states @ scenario.X.A.T - scenario.X.b > 0):
        problems.append("a state outside X")
    triggers = list(run.trigger_times)
    gaps = np.diff(triggers + [T])
    if triggers[:1] != [0] or np.any(gaps < 1) or np.any(gaps > settings.T_max):
        problems.append(f"trigger instants {triggers} break 1 <= gap <= T_max")
    rho = direct_task(scenario.task, states)
    if not rho >= 0:
        problems.append(f"independent robustness {rho!r} < 0")
    if not run.satisfied or not run.robustness >= 0:
        problems.append(f"run not satisfied (robustness {run.robustness!r})")
    bad = sorted({e.kind for e in run.events if e.kind in FORBIDDEN})
    if bad:
        problems.append(f"events {bad}")
    return problems
