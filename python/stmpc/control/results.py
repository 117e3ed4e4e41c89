"""Results of closed-loop runs: one :class:`RunResult` per run, and their summary."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Event:
    """Something the controller had to handle: ``kind`` at instant ``t``, with details.

    Kinds: ``infeasible`` (Problem 1 had no solution at the threshold, DESIGN.md §3.3), then
    ``relaxed_margin`` (solved at the largest achievable margin, or the max-robustness inputs,
    keeping the robust first step) or ``deepest_step`` (the sets' one-step controller);
    ``robust_step_infeasible`` (no input keeps every successor in the next feasible set: the
    state is outside the sets; planned without the step), ``no_solution`` / ``solver_error``
    (no usable solution at all), ``time_limit`` (incumbent used), ``unsafe_first_step`` (the
    belief one step ahead is outside the feasible sets, so the input applied for that step may
    lose the task — only without the robust first step or off the model), ``outside_belief``
    (observation in no predicted piece, §3.4), ``violation`` (a sub-task can no longer be met
    and is dropped, §3.8), ``robust_step_unavailable`` (no next feasible set to impose the
    robust first step on), ``measurement_dropped`` (a trigger's measurement was lost),
    ``numerical_fallback`` (a set operation failed and its safe reading was taken). With the
    robust first step, on the model and from ``x0`` in the sets, only the first group, the
    solver outcomes and ``numerical_fallback`` occur.
    """

    t: int
    kind: str
    detail: str = ""

    def to_dict(self) -> dict:
        """JSON-friendly form."""
        return {"t": self.t, "kind": self.kind, "detail": self.detail}


@dataclass(frozen=True, eq=False)
class RunResult:
    """One closed-loop run over ``0..T``.

    ``states`` ``(T+1, n)``, ``inputs`` ``(T, m)``, ``disturbances`` ``(T, n)``;
    ``trigger_times`` the instants at which the state was observed and Problem 1 solved
    (first ``0``); ``cost`` ``J`` of the run (:mod:`stmpc.problem.cost`): the applied inputs'
    ``Σ_t u_tᵀ R u_t`` (or L1), plus any state terms on the realised ``x_1 … x_T``;
    ``robustness`` of the whole task on the realised trajectory, recomputed from the states;
    ``plan_times`` / ``trigger_compute`` the solve and trigger-procedure times (s) at each
    trigger.
    """

    seed: int
    mode: str
    states: np.ndarray
    inputs: np.ndarray
    disturbances: np.ndarray
    trigger_times: tuple[int, ...]
    cost: float
    robustness: float
    events: tuple[Event, ...] = ()
    plan_times: tuple[float, ...] = ()
    trigger_compute: tuple[float, ...] = ()
    stop_reasons: tuple[str, ...] = ()
    remaining_sets: tuple[tuple[int, ...], ...] = field(default=())
    wall_time: float = 0.0

    @property
    def satisfied(self) -> bool:
        """``ρ ≥ 0`` on the realised trajectory."""
        return bool(self.robustness >= 0.0)

    @property
    def samples(self) -> int:
        """Number of observations (trigger instants)."""
        return len(self.trigger_times)

    @property
    def intervals(self) -> np.ndarray:
        """Lengths of the intervals between trigger instants, the last one ending at ``T``."""
        T = self.inputs.shape[0]
        return np.diff(np.append(np.asarray(self.trigger_times), T))

    @property
    def mean_interval(self) -> float:
        """Mean trigger interval of the run."""
        return float(np.mean(self.intervals))

    def to_dict(self) -> dict:
        """The JSON form of a run (DESIGN.md; documented keys plus diagnostics)."""
        return {
            "seed": self.seed,
            "mode": self.mode,
            "states": self.states.tolist(),
            "inputs": self.inputs.tolist(),
            "disturbances": self.disturbances.tolist(),
            "trigger_times": list(self.trigger_times),
            "intervals": self.intervals.tolist(),
            "cost": self.cost,
            "robustness": self.robustness,
            "satisfied": self.satisfied,
            "samples": self.samples,
            "mean_interval": self.mean_interval,
            "events": [e.to_dict() for e in self.events],
            "stop_reasons": list(self.stop_reasons),
            "remaining_sets": [list(s) for s in self.remaining_sets],
            "plan_times": list(self.plan_times),
            "trigger_compute_times": list(self.trigger_compute),
            "wall_time": self.wall_time,
        }


def summarize(runs: Sequence[RunResult]) -> dict:
    """Mean trigger interval, samples per run, mean cost, satisfaction rate and event counts."""
    if not runs:
        return {"runs": 0}
    events = Counter(e.kind for r in runs for e in r.events)
    return {
        "runs": len(runs),
        "mean_trigger_interval": float(np.mean([r.mean_interval for r in runs])),
        "samples_per_run": float(np.mean([r.samples for r in runs])),
        "mean_cost": float(np.mean([r.cost for r in runs])),
        "std_cost": float(np.std([r.cost for r in runs])),
        "satisfaction_rate": float(np.mean([r.satisfied for r in runs])),
        "min_robustness": float(np.min([r.robustness for r in runs])),
        "events": dict(sorted(events.items())),
        "runs_with_infeasible": int(sum(any(e.kind == "infeasible" for e in r.events)
                                        for r in runs)),
    }
