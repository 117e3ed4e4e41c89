"""Space robustness (Donzé–Maler) of tasks of the fragment on discrete-time trajectories.

Semantics (DESIGN.md §1), at instant 0 of a trajectory ``x_0 … x_K``:

* state formula φ at ``t``: ``ρ_φ(t) = max_j min_k μ_jk(x_t)`` (exact DNF,
  :func:`stmpc.spec.regions.region_of`); ``true`` is ``+∞``, ``false`` is ``−∞``;
* ``G[a,b] φ``: ``min_{t ∈ [a,b]} ρ_φ(t)``;  ``F[a,b] φ``: ``max_{t ∈ [a,b]} ρ_φ(t)``;
* ``φ1 U'[a,b] φ2``: ``max_{t' ∈ [a,b]} min(ρ_φ2(t'), min_{t'' ∈ [a,t']} ρ_φ1(t''))``;
* ``φ1 U[a,b] φ2``:  ``max_{t' ∈ [a,b]} min(ρ_φ2(t'), min_{t'' ∈ [0,t']} ρ_φ1(t''))``;
* a task ``Φ_1 ∧ … ∧ Φ_N``: the minimum over its parts.

The rewritings of the normal form are exact for robustness as well: ``F = true U'`` because
``min(ρ, +∞) = ρ``, and ``U = U' ∧ G[0,a] φ1`` because ``[0,t'] = [0,a] ∪ [a,t']`` for every
``t' ≥ a`` and min distributes over max. Windows with no instant follow the usual conventions
(a min over nothing is ``+∞``, a max over nothing is ``−∞``).

Every function is vectorised: robustness traces have shape ``(..., K+1)``, a window operator
reduces the last axis, and the witness search of an until is one cumulative minimum
(``np.minimum.accumulate``) followed by one maximum.
"""

from __future__ import annotations

import numpy as np

from stmpc.spec.ast import (
    Always,
    Eventually,
    StateFormula,
    Task,
    TemporalFormula,
    Until,
    UntilPrime,
)
from stmpc.spec.normal_form import NormalForm, SubTask
from stmpc.spec.regions import region_of


# --------------------------------------------------------------------------- validation
def _as_states(states: np.ndarray, ndim: int, what: str) -> np.ndarray:
    """``states`` as a finite float array with exactly ``ndim`` axes."""
    arr = np.asarray(states, dtype=float)
    if arr.ndim != ndim:
        shape = "(K+1, n)" if ndim == 2 else "(R, K+1, n)"
        raise ValueError(f"{what} must have shape {shape}; got an array of shape {arr.shape}")
    if arr.shape[-2] == 0 or arr.shape[-1] == 0:
        raise ValueError(f"{what} has no instant or no state component (shape {arr.shape})")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} has non-finite entries")
    return arr


# --------------------------------------------------------------------------- trace helpers
def state_trace(formula: StateFormula, states: np.ndarray) -> np.ndarray:
    """``ρ_φ(x_t)`` for every instant: states ``(..., K+1, n)`` give shape ``(..., K+1)``.

    Exact DNF evaluation ``max_j min_k μ_jk(x_t)`` (DESIGN.md §1).
    """
    states = np.asarray(states, dtype=float)
    return region_of(formula, states.shape[-1]).robustness(states)


def always_value(rho: np.ndarray, a: int, b: int) -> np.ndarray:
    """``min_{t ∈ [a,b]} rho[..., t]`` (``+∞`` for an empty window); shape ``rho.shape[:-1]``."""
    window = rho[..., a : b + 1]
    if window.shape[-1] == 0:
        return np.full(rho.shape[:-1], np.inf)
    return window.min(axis=-1)


def eventually_value(rho: np.ndarray, a: int, b: int) -> np.ndarray:
    """``max_{t ∈ [a,b]} rho[..., t]`` (``−∞`` for an empty window); shape ``rho.shape[:-1]``."""
    window = rho[..., a : b + 1]
    if window.shape[-1] == 0:
        return np.full(rho.shape[:-1], -np.inf)
    return window.max(axis=-1)


def until_value(
    keep: np.ndarray, reach: np.ndarray, a: int, b: int, keep_from: int
) -> np.ndarray:
    """``max_{t' ∈ [a,b]} min(reach[t'], min_{t'' ∈ [keep_from, t']} keep[t''])``.

    ``keep_from = a`` is ``U'`` and ``keep_from = 0`` is ``U`` (DESIGN.md §1); the witness
    instant ``t'`` is included in the keep window. Traces ``(..., K+1)``, ``keep_from ≤ a``;
    the result has shape ``(..., )`` and is ``−∞`` for an empty window ``a > b``.
    """
    if keep_from > a:
        raise ValueError(f"the keep window starts at {keep_from}, after the witness window's {a}")
    if a > b:
        return np.full(keep.shape[:-1], -np.inf)
    held = np.minimum.accumulate(keep[..., keep_from : b + 1], axis=-1)[..., a - keep_from :]
    return np.minimum(held, reach[..., a : b + 1]).max(axis=-1)


# --------------------------------------------------------------------------- task formulae
def _part_value(part: TemporalFormula, states: np.ndarray) -> np.ndarray:
    """Robustness at instant 0 of one temporal part, states ``(..., K+1, n)`` -> ``(...)``."""
    a, b = part.interval.a, part.interval.b
    if isinstance(part, Always):
        return always_value(state_trace(part.body, states), a, b)
    if isinstance(part, Eventually):
        return eventually_value(state_trace(part.body, states), a, b)
    if isinstance(part, (Until, UntilPrime)):
        keep_from = 0 if isinstance(part, Until) else a
        keep = state_trace(part.left, states)
        reach = state_trace(part.right, states)
        return until_value(keep, reach, a, b, keep_from)
    raise TypeError(f"not a temporal formula: {part!r}")  # pragma: no cover - Task validates


def _task_value(task: Task, states: np.ndarray) -> np.ndarray:
    if states.shape[-2] <= task.end:
        raise ValueError(
            f"the task looks at instant {task.end}, but the trajectory has only "
            f"{states.shape[-2]} instants x_0..x_{states.shape[-2] - 1}"
        )
    return np.min([_part_value(part, states) for part in task.parts], axis=0)


def part_robustness(part: TemporalFormula, states: np.ndarray) -> float:
    """``ρ`` at instant 0 of one temporal formula (F, G, U or U') on states ``(K+1, n)``.

    Evaluated on the formula as written (DESIGN.md §1), needs ``K ≥ b``.
    """
    arr = _as_states(states, 2, "states")
    if arr.shape[0] <= part.interval.b:
        raise ValueError(
            f"the formula looks at instant {part.interval.b}, but the trajectory has only "
            f"{arr.shape[0]} instants"
        )
    return float(_part_value(part, arr))


def task_robustness(task: Task, states: np.ndarray) -> float:
    """``ρ`` at instant 0 of ``task`` on the trajectory ``states = x_0 … x_K``, shape ``(K+1, n)``.

    The task is evaluated as written (F, G, U, U' on the syntax tree, DESIGN.md §1), as the
    minimum over its parts. Requires ``K ≥ task.end``; raises :class:`ValueError` otherwise.
    """
    return float(_task_value(task, _as_states(states, 2, "states")))


def task_robustness_batch(task: Task, states: np.ndarray) -> np.ndarray:
    """:func:`task_robustness` of ``R`` trajectories at once: states ``(R, K+1, n)`` -> ``(R,)``."""
    return np.asarray(_task_value(task, _as_states(states, 3, "states")), dtype=float)


# --------------------------------------------------------------------------- normal form
def _subtask_value(
    form: NormalForm,
    i: int,
    states: np.ndarray,
    t0: int,
    start: int | None,
    offset: float = 0.0,
) -> np.ndarray:
    """Robustness of ``Φ_i^{[s, b_i]}`` on ``states[..., k, :] = x_{t0+k}``, shape ``(...)``.

    ``offset`` is added to the state-formula robustness at instant ``t0`` (see
    :func:`remaining_robustness_offset`).
    """
    if not 0 <= i < len(form.subtasks):
        raise ValueError(f"sub-task index {i} is out of range 0..{len(form.subtasks) - 1}")
    sub: SubTask = form.subtasks[i]
    s = sub.a if start is None else max(sub.a, int(start))
    batch = states.shape[:-2]
    if s > sub.b:  # empty window: a G holds vacuously, a U' has no witness left
        return np.full(batch, np.inf if sub.kind == "G" else -np.inf)
    last = t0 + states.shape[-2] - 1
    if s < t0:
        raise ValueError(
            f"sub-task {i} starts at instant {s}, before the trajectory's first instant t0 = {t0}"
        )
    if last < sub.b:
        raise ValueError(
            f"sub-task {i} ends at instant {sub.b}, but the trajectory ends at instant {last}"
        )
    lo, hi = s - t0, sub.b - t0
    window = states[..., : hi + 1, :]
    keep = state_trace(sub.keep, window)
    if offset:
        keep = keep.copy()
        keep[..., 0] += offset
    if sub.kind == "G":
        return always_value(keep, lo, hi)
    reach = state_trace(sub.reach, window)
    if offset:
        reach = reach.copy()
        reach[..., 0] += offset
    return until_value(keep, reach, lo, hi, lo)


def subtask_robustness(
    form: NormalForm,
    i: int,
    states: np.ndarray,
    t0: int = 0,
    start: int | None = None,
) -> float:
    """``ρ`` of ``Φ_i^{[s, b_i]}`` with ``s = max(a_i, start)`` (``s = a_i`` without ``start``).

    ``states`` has shape ``(K+1, n)`` with ``states[k] = x_{t0+k}``; it must cover ``[s, b_i]``
    (``t0 ≤ s`` and ``t0 + K ≥ b_i``), else :class:`ValueError`. For a G the value is
    ``min_{t ∈ [s,b_i]} ρ_H(x_t)``; for a U' it is
    ``max_{t' ∈ [s,b_i]} min(ρ_H²(x_{t'}), min_{t'' ∈ [s,t']} ρ_H¹(x_{t''}))`` (paper Def. 2,
    the start of the operator moved from ``a_i`` to ``s``). An empty window (``s > b_i``) gives
    ``+∞`` for a G and ``−∞`` for a U'.
    """
    arr = _as_states(states, 2, "states")
    return float(_subtask_value(form, i, arr, int(t0), start))


def _remaining_value(
    form: NormalForm,
    indices: frozenset[int],
    states: np.ndarray,
    t0: int,
    offset: float,
) -> np.ndarray:
    t0 = int(t0)
    unknown = [i for i in indices if not 0 <= i < len(form.subtasks)]
    if unknown:
        raise ValueError(f"sub-task indices {sorted(unknown)} are out of range")
    values = [np.full(states.shape[:-2], np.inf)]
    for i in sorted(indices & form.effective(t0)):
        values.append(_subtask_value(form, i, states, t0, t0, offset))
    for i in sorted(indices & form.after(t0)):
        values.append(_subtask_value(form, i, states, t0, None, offset))
    return np.min(values, axis=0)


def remaining_robustness(
    form: NormalForm, indices: frozenset[int], states: np.ndarray, t0: int
) -> float:
    """``ρ`` of the I-remaining formula ``Φ̂_{t0}^I`` (paper Def. 2) on ``states[k] = x_{t0+k}``.

    ``Φ̂_{t0}^I = ∧_{i ∈ I ∩ 𝓘_{t0}} Φ_i^{[t0,b_i]} ∧ ∧_{i ∈ I ∩ 𝓘_{>t0}} Φ_i^{[a_i,b_i]}``;
    indices of ``I`` whose window has ended (``b_i < t0``) are not part of it. ``states`` has
    shape ``(T−t0+1, n)`` (at least up to the last ``b_i`` involved). No index gives ``+∞``.
    """
    arr = _as_states(states, 2, "states")
    return float(_remaining_value(form, frozenset(indices), arr, t0, 0.0))


def remaining_robustness_batch(
    form: NormalForm, indices: frozenset[int], states: np.ndarray, t0: int
) -> np.ndarray:
    """:func:`remaining_robustness` of ``R`` trajectories: states ``(R, T−t0+1, n)`` -> ``(R,)``."""
    arr = _as_states(states, 3, "states")
    return np.asarray(_remaining_value(form, frozenset(indices), arr, t0, 0.0), dtype=float)


def remaining_robustness_offset(
    form: NormalForm,
    indices: frozenset[int],
    states: np.ndarray,
    t0: int,
    offset: float,
) -> float:
    """``ρ`` of ``Φ̂_{t0}^I`` with every state-formula robustness at instant ``t0`` raised by
    ``offset`` (later instants unchanged); states as in :func:`remaining_robustness`.

    This is the robustness constraint of Problem 1 (DESIGN.md §3.6): ``x_{t0}`` is observed,
    its own constraints need margin 0 and the margin ``K`` applies from ``t0 + 1`` on, which is
    exactly ``remaining_robustness_offset(form, I, states, t0, K) ≥ K``. (Each value at ``t0``
    enters only through min and max, so ``ρ(t0) + K ≥ K ⟺ ρ(t0) ≥ 0``; for a state formula
    ``max_j min_k (μ_jk + K) = ρ_φ + K``.)
    """
    arr = _as_states(states, 2, "states")
    return float(_remaining_value(form, frozenset(indices), arr, t0, float(offset)))
