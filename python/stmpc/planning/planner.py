"""Problem 1 (paper §III, DESIGN.md §2, §3.3, §3.6): the open-loop STL optimiser.

At instant ``t`` with observed ``x_t``, remaining set ``I`` and threshold ``K``::

    minimise    J(u_t, …, u_{T−1})
    subject to  u_k ∈ U,  x_{k} ∈ X (k = t+1..T),  x_{k+1} = A x_k + B u_k,
                ρ of the I-remaining formula with margins  m_t = 0,  m_s = K (s > t),

i.e. every predicate the formula needs at instant ``s`` holds with margin ``m_s`` (the state
at ``t`` is observed and fixed, DESIGN.md §3.6). Optional extra disjunctions on the first
input, ``∨_j (G_j u_t ≤ g_j)``, come from the closed loop (DESIGN.md §3.7).

:class:`Planner` caches, per scenario, everything that depends only on ``t`` (prediction
matrices, the ``X``/``U`` rows, the Hessian) or on ``(t, I)`` (the unrolled formula in input
space, and its simplified trees); :func:`plan` uses one planner per scenario object. When
Problem 1 is infeasible a second solve maximises the margin (DESIGN.md §3.3); its inputs are
returned.

Choices made here: a predicate at the observed instant holds when its value is ``≥ −1e-9``
(:data:`~stmpc.planning.instance.CONSTANT_TOL`); the max-robustness solve uses the engine of
the main solve (bnb: the exact LP branch and bound; scip: a MILP); ``solve_time`` runs from
the call to the end of the last solve (the robustness of the answer is evaluated after it).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from stmpc.errors import SolverError
from stmpc.planning.bnb import maximise_margin_bnb, solve_bnb
from stmpc.planning.condensed import CondensedDynamics, condense
from stmpc.planning.cost_terms import hessian as cost_hessian
from stmpc.planning.cost_terms import linear_term
from stmpc.planning.encoding import encode_formula
from stmpc.planning.instance import (
    MARGIN_CAP,
    CompiledRows,
    FirstInputChoices,
    Problem1Instance,
    compile_rows,
    instantiate,
)
from stmpc.planning.l1_bnb import solve_l1_bnb
from stmpc.planning.result import PlannerSettings, PlanResult
from stmpc.problem.cost import L1InputCost
from stmpc.semantics.robustness import remaining_robustness, remaining_robustness_offset

if TYPE_CHECKING:  # the scenario module imports stmpc.problem.cost
    from stmpc.problem.scenario import Scenario

_CACHE_LIMIT = 4096


class Planner:
    """Problem 1 for one :class:`~stmpc.problem.scenario.Scenario`, with caches.

    Thread-unsafe (the caches are plain dicts); one planner per scenario and thread.
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.form = scenario.normal_form
        self._dynamics: dict[int, CondensedDynamics] = {}
        self._rows: dict[tuple[int, frozenset[int]], CompiledRows] = {}
        self._hessian: dict[int, np.ndarray] = {}

    # ----------------------------------------------------------------- caches
    def dynamics(self, t: int) -> CondensedDynamics:
        """The :class:`~stmpc.planning.condensed.CondensedDynamics` at ``t`` (cached)."""
        if t not in self._dynamics:
            sc = self.scenario
            self._dynamics[t] = condense(sc.system, sc.X, sc.U, t, sc.horizon)
        return self._dynamics[t]

    def rows(self, t: int, indices: frozenset[int]) -> CompiledRows:
        """The rows of Problem 1 at ``(t, I)`` (cached)."""
        key = (t, indices)
        if key not in self._rows:
            if len(self._rows) >= _CACHE_LIMIT:
                self._rows.clear()
            self._rows[key] = compile_rows(self.dynamics(t), encode_formula(self.form, indices, t))
        return self._rows[key]

    def hessian(self, t: int) -> np.ndarray:
        """``H`` ``(N·m, N·m)`` of the quadratic cost at ``t`` (cached): ``2·blockdiag(R, …,
        R)`` so that ``½ uᵀHu = Σ_k u_kᵀ R u_k``, plus the state terms' ``Σ_k Γ_kᵀ(W_k +
        W_kᵀ)Γ_k`` when the cost has them (:mod:`stmpc.planning.cost_terms`)."""
        if t not in self._hessian:
            self._hessian[t] = cost_hessian(self.scenario.cost, self.dynamics(t))
        return self._hessian[t]

    def cost_of(self, t: int, x: np.ndarray, inputs: np.ndarray) -> float:
        """``J`` of ``inputs`` ``(k, m)`` applied from ``(t, x_t = x)`` on the nominal states
        they lead to (the state terms' ``x_{t+1} … x_{t+k}``; terminal weight when
        ``t + k = T``)."""
        cost = self.scenario.cost
        inputs = np.asarray(inputs, dtype=float).reshape(-1, self.scenario.system.m)
        if not cost.has_state_terms:
            return float(cost.evaluate(inputs))
        states = self.scenario.system.simulate(np.asarray(x, dtype=float), inputs)
        return float(cost.evaluate(inputs, states, start=t,
                                   final=t + inputs.shape[0] == self.scenario.horizon))

    # ----------------------------------------------------------------- solve
    def plan(self, t: int, x: np.ndarray, indices: frozenset[int], K: float, *,
             first_input_choices: FirstInputChoices = (),
             settings: PlannerSettings | None = None,
             warm_start: PlanResult | None = None) -> PlanResult:
        """Solve Problem 1 at ``(t, x, I, K)``; see :func:`plan`."""
        start = time.perf_counter()
        settings = settings or PlannerSettings()
        t, x, indices, K = self._validate(t, x, indices, K)
        deadline = start + settings.time_limit
        solver = self._solver_name(settings)
        notes = []
        compiled = self.rows(t, indices)
        inst = instantiate(compiled, x, K, first_input_choices)
        try:
            status, u, nodes, gap, note = self._solve(inst, solver, settings, deadline,
                                                      shifted_guess(warm_start, inst.steps))
        except SolverError as exc:
            status, u, nodes, gap, note = "error", None, 0, float("nan"), str(exc)
        notes.append(note)
        max_rob = float("nan")
        if status == "infeasible":
            try:
                max_rob, u_max, more_nodes, note = self._max_robustness(
                    compiled, x, first_input_choices, solver, settings, deadline)
            except SolverError as exc:
                max_rob, u_max, more_nodes = float("nan"), None, 0
                note = f"the max-robustness solve failed: {exc}"
            nodes += more_nodes
            notes.append(note)
            u = u_max
        solve_time = time.perf_counter() - start
        return self._result(status, inst, indices, u, K, max_rob, solve_time, solver, nodes,
                            gap, "; ".join(n for n in notes if n))

    def _validate(self, t: int, x: np.ndarray, indices: frozenset[int], K: float
                  ) -> tuple[int, np.ndarray, frozenset[int], float]:
        T = self.scenario.horizon
        if int(t) != t or not 0 <= t <= T:
            raise ValueError(f"t = {t} is not an instant of [0, T = {T}]")
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.shape != (self.scenario.system.n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"x must be {self.scenario.system.n} finite numbers, got {x}")
        indices = frozenset(int(i) for i in indices)
        if not indices <= self.form.all_indices:
            raise ValueError(f"indices {sorted(indices - self.form.all_indices)} are not "
                             f"sub-tasks of the normal form (0..{len(self.form.subtasks) - 1})")
        if not np.isfinite(K) or K < 0:
            raise ValueError(f"K must be a finite number >= 0, got {K}")
        return int(t), x, indices, float(K)

    def _solver_name(self, settings: PlannerSettings) -> str:
        if settings.solver == "scip":
            return "scip"
        return "bnb"

    def _solve(self, inst: Problem1Instance, solver: str, settings: PlannerSettings,
               deadline: float, guess: np.ndarray | None = None
               ) -> tuple[str, np.ndarray | None, int, float, str]:
        """``(status, u, nodes, gap, message)`` of the main solve."""
        if inst.tree.false_reason:
            return "infeasible", None, 0, float("nan"), inst.tree.false_reason
        if inst.steps == 0:
            return "optimal", np.zeros(0), 0, 0.0, ""
        if solver == "bnb" and isinstance(self.scenario.cost, L1InputCost):
            out = solve_l1_bnb(inst, self.scenario.cost.weight(inst.m), gap=settings.gap,
                               deadline=deadline)
            status, u, nodes, gap, message = out.status, out.u, out.nodes, out.gap, ""
        elif solver == "bnb":
            f, c = linear_term(self.scenario.cost, self.dynamics(inst.t), inst.x)
            out = solve_bnb(inst, self.hessian(inst.t), gap=settings.gap, deadline=deadline,
                            guess=guess, f=f, c=c)
            status, u, nodes, gap, message = out.status, out.u, out.nodes, out.gap, ""
        else:
            from stmpc.planning.scip_adapter import solve_scip

            remaining = max(deadline - time.perf_counter(), 1e-3)
            res = solve_scip(inst, self.scenario.cost, time_limit=remaining, gap=settings.gap,
                             verbose=settings.verbose)
            status, u, nodes, gap, message = (res.status, res.u, res.nodes, res.gap,
                                              res.message)
        if status not in ("optimal", "time_limit"):
            u = None
        return status, u, nodes, gap, message

    def _max_robustness(self, compiled: CompiledRows, x: np.ndarray,
                        choices: FirstInputChoices, solver: str, settings: PlannerSettings,
                        deadline: float) -> tuple[float, np.ndarray | None, int, str]:
        """``(ρ*, u, nodes, message)``: the largest margin for which Problem 1 is feasible.

        Tried in order: margin 0 at ``t`` with the first-input choices, without them, then
        with the margin at ``t`` too (when ``x_t`` itself violates what the formula needs).
        """
        variants = ([(False, True), (False, False), (True, True), (True, False)] if choices
                    else [(False, False), (True, False)])
        nodes = 0
        for at_t, use_choices in variants:
            inst = instantiate(compiled, x, None, choices if use_choices else (),
                               margin_at_t=at_t)
            if inst.tree.false_reason:
                continue
            if inst.steps == 0:
                value, u, status = self._constant_margin(inst), np.zeros(0), "optimal"
            elif solver == "bnb":
                out = maximise_margin_bnb(inst, gap=settings.gap, deadline=deadline)
                value, u, status, nodes = out.value, out.u, out.status, nodes + out.nodes
            else:
                from stmpc.planning.scip_adapter import solve_scip

                remaining = max(deadline - time.perf_counter(), 1e-3)
                res = solve_scip(inst, None, time_limit=remaining, gap=settings.gap,
                                 verbose=settings.verbose)
                value, u, status, nodes = res.objective, res.u, res.status, nodes + res.nodes
            if status == "no_solution":
                return (float("nan"), None, nodes,
                        "the max-robustness solve hit the time limit without a solution")
            if status not in ("optimal", "time_limit"):
                continue
            notes = []
            if at_t:
                notes.append("x_t violates the formula at the observed instant; "
                             "max_robustness applies the margin at t too")
            if choices and not use_choices:
                notes.append("max_robustness ignores the first-input choices "
                             "(infeasible with them)")
            if status == "time_limit":
                notes.append("the max-robustness solve hit the time limit")
            if value >= MARGIN_CAP * (1 - 1e-9):
                value = float("inf")
            return float(value), u, nodes, "; ".join(notes)
        return float("nan"), None, nodes, "no input sequence satisfies the hard constraints"

    @staticmethod
    def _constant_margin(inst: Problem1Instance) -> float:
        shifted = inst.shift > 0
        return float(np.min(inst.beta0[shifted])) if np.any(shifted) else float("inf")

    def _result(self, status: str, inst: Problem1Instance, indices: frozenset[int],
                u: np.ndarray | None, K: float, max_rob: float, solve_time: float, solver: str,
                nodes: int, gap: float, message: str) -> PlanResult:
        sc = self.scenario
        N, m, n = inst.steps, sc.system.m, sc.system.n
        if u is None:
            inputs = np.full((N, m), np.nan)
            states = np.full((N + 1, n), np.nan)
            states[0] = inst.x
            cost = rob = margin_rob = float("nan")
        else:
            u = np.asarray(u, dtype=float).reshape(-1)
            inputs = u.reshape(N, m)
            states = self.dynamics(inst.t).states(inst.x, u)
            cost = float(sc.cost.evaluate(inputs, states, start=inst.t))
            rob = remaining_robustness(self.form, indices, states, inst.t)
            margin_rob = remaining_robustness_offset(self.form, indices, states, inst.t, K)
        return PlanResult(status=status, inputs=inputs, states=states, cost=cost,
                          robustness=float(rob), margin_robustness=float(margin_rob),
                          max_robustness=float(max_rob), solve_time=solve_time, solver=solver,
                          nodes=int(nodes), gap=float(gap), message=message)


_PLANNERS: weakref.WeakKeyDictionary[Scenario, Planner] = weakref.WeakKeyDictionary()


def planner_for(scenario: Scenario) -> Planner:
    """The cached :class:`Planner` of ``scenario`` (one per scenario object)."""
    planner = _PLANNERS.get(scenario)
    if planner is None:
        planner = Planner(scenario)
        _PLANNERS[scenario] = planner
    return planner


def shifted_guess(previous: PlanResult | None, steps: int) -> np.ndarray | None:
    """The last ``steps`` inputs of an earlier plan of the same run, flat (``None`` when
    there is none, it is shorter or not finite): the previous plan shifted to ``t``."""
    if previous is None or previous.inputs.shape[0] < steps or steps == 0:
        return None
    tail = np.asarray(previous.inputs[previous.inputs.shape[0] - steps:], dtype=float)
    return tail.reshape(-1) if np.all(np.isfinite(tail)) else None


def plan(scenario: Scenario, t: int, x: np.ndarray, indices: frozenset[int], K: float, *,
         first_input_choices: Sequence[Sequence[tuple[np.ndarray, np.ndarray]]] = (),
         settings: PlannerSettings | None = None,
         warm_start: PlanResult | None = None) -> PlanResult:
    """Solve Problem 1 at instant ``t`` from the observed state ``x`` (shape ``(n,)``) for
    the remaining set ``indices`` and threshold ``K ≥ 0`` (paper §III, DESIGN.md §2, §3.6).

    ``first_input_choices``: extra constraints ``∨_j (G_j u_t ≤ g_j)`` on the first input,
    one disjunction per entry, ``G_j`` of shape ``(q_j, m)`` (DESIGN.md §3.7), or ``(q_j, p·m)``
    acting on the first ``p`` inputs ``u_t … u_{t+p−1}`` (state targets, DESIGN.md §3.10,
    :mod:`stmpc.planning.state_targets`). Never raises
    for an infeasible problem or a solver failure (see :class:`PlanResult` ``status``); raises
    :class:`ValueError` for arguments outside the problem (``t`` outside ``[0, T]``, a wrong
    shape, an unknown index, a negative ``K``). ``warm_start``: an earlier plan of the same
    run (same horizon); its inputs from ``t`` on seed the branch and bound's incumbent
    (:func:`~stmpc.planning.bnb.solve_bnb` ``guess``); the optimum does not depend on it.
    """
    return planner_for(scenario).plan(t, x, indices, K, first_input_choices=first_input_choices,
                                      settings=settings, warm_start=warm_start)
