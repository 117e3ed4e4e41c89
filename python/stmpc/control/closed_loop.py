"""Algorithm 1: the self-triggered closed loop, and the periodic and open-loop baselines.

At a trigger instant ``t_s`` the controller observes ``x``, refines its belief, solves
Problem 1 for the remaining set, runs the trigger-time procedure and applies
``u*_{t_s : t_s+τ−1}`` open loop until ``t_s + τ`` (paper Alg. 1). Settled here (DESIGN.md §3):

* §3.3 — Problem 1 infeasible: the event is recorded, the first input is applied and the next
  instant is observed. With the robust first step the fallback keeps it (:meth:`_relax`:
  Problem 1 at the largest achievable margin, the max-robustness inputs, the sets' deepest
  step); only a state outside the sets is planned without it.
* §3.4 — an observation in no predicted piece: recorded; the remaining set is recomputed from
  the observed history (updates credited only at observed instants, which never declares a
  sub-task done that may not be).
* §3.6 — the current instant has margin 0 in Problem 1 (in the planner).
* §3.7 — the robust first step (``ControllerSettings.robust_first_step``, on by default): the
  first input must keep every successor inside one member of ``𝔛_{t_s+1}^{I'}``.
* §3.8 — a sub-task that can no longer be met is recorded as a violation and dropped.
* §3.9 — tolerances (:mod:`stmpc.tolerances`): the trigger procedure reads the sets inward
  (:class:`~stmpc.control.robust_step.InwardSets`), the robust first step and Problem 1 aim
  ``TARGET_MARGIN`` inside.
* §3.10 — plan for the interval (``ControllerSettings.interval_aware``, off by default): after
  the default plan and its interval, :class:`~stmpc.control.interval_plan.IntervalPlanner`
  looks for a plan within ``(1 + interval_budget)·J*`` that earns a longer one (event
  ``interval_plan`` when one is applied; the robust first step is kept on every candidate).

``mode``: ``"self_triggered"`` (Algorithm 1), ``"periodic"`` (observe and re-solve at every
instant) or ``"open_loop"`` (solve once at 0, never observe again). The controller never
simulates the plant: :func:`stmpc.control.simulate.simulate` joins it to a plant, e.g. the
``adversarial`` one (:class:`~stmpc.control.plant.AdversarialPlant`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np

from stmpc.control.interval_plan import IntervalPlanner
from stmpc.control.plant import AdversarialPlant, LinearPlant
from stmpc.control.results import Event, RunResult
from stmpc.control.robust_step import InwardSets, RobustStep, satisfies
from stmpc.errors import StmpcError
from stmpc.geometry import ops
from stmpc.io.cache import load_or_compute
from stmpc.planning import PlannerSettings, PlanResult, plan
from stmpc.planning.planner import planner_for
from stmpc.problem.enums import MODES
from stmpc.problem.scenario import ControllerSettings, Scenario
from stmpc.reach.backends import make_backend
from stmpc.reach.belief import Belief, Piece, predict, refine
from stmpc.reach.feasible_sets import FeasibleSets
from stmpc.reach.safe_backend import SafeBackend
from stmpc.reach.task_geometry import TaskGeometry
from stmpc.reach.trigger import TriggerContext, TriggerResult, is_safe, trigger_time
from stmpc.tolerances import GEOMETRY_TOL, TARGET_MARGIN


@dataclass(frozen=True)
class RunOptions:
    """How one run is simulated: the disturbance model, the run's seed, and how far the plant
    may leave the model.

    The plant applies ``w_t = scale · ŵ_t + bias`` with ``ŵ_t`` drawn from ``W`` by the model:
    ``scale > 1`` or a nonzero ``bias`` take the disturbance outside ``W`` (an off-model plant,
    DESIGN.md §3.4). ``drop_measurements``: instants at which a trigger's measurement is lost;
    the controller then keeps applying its last plan for one more step, predicts its belief
    through that step, and measures at the next instant (event ``measurement_dropped``).
    ``disturbance``: ``uniform``, ``vertex``, ``zero`` or ``adversarial``
    (:mod:`stmpc.control.plant`). ``x0``: the run's initial state (default: the scenario's).
    """

    disturbance: str = "uniform"
    seed: int = 0
    scale: float = 1.0
    bias: tuple[float, ...] | None = None
    drop_measurements: tuple[int, ...] = ()
    x0: tuple[float, ...] | None = None


@dataclass(frozen=True, eq=False)
class Decision:
    """What the controller decided at a measurement instant ``t``.

    ``inputs`` ``(τ, m)``: apply ``inputs[k]`` at ``t + k``; measure again at ``next_t = t + τ``
    (``next_t = T`` ends the task). ``reason``: why the interval stopped (the trigger
    procedure's stop reason, ``"periodic"``, ``"open_loop"``, ``"infeasible"`` or
    ``"measurement_dropped"``). ``events``: the events of this decision. ``remaining``: the
    remaining set ``I`` the controller holds at ``t``. ``assumed``: at a measurement in no
    predicted piece (DESIGN.md §3.4), what the controller assumed instead (else ``None``).
    ``feasible``: whether ``inputs`` are a solution of Problem 1 (with the robust first step
    when it is on).
    """

    t: int
    inputs: np.ndarray
    next_t: int
    reason: str
    events: tuple[Event, ...] = ()
    remaining: tuple[int, ...] = ()
    assumed: str | None = None
    feasible: bool = True

    @property
    def tau(self) -> int:
        """The trigger interval ``next_t − t``."""
        return self.next_t - self.t


class SelfTriggeredController:
    """Algorithm 1 for one problem and one set of controller settings, step by step.

    Construction computes (or loads from the cache) the robust feasible sets and prepares the
    set backend. :meth:`start` takes ``x_0`` and returns the first :class:`Decision`;
    :meth:`measure` takes the measurement at the decision's ``next_t`` and returns the next one.
    The controller never simulates the plant: :func:`stmpc.control.simulate.simulate` joins it
    to a :class:`~stmpc.control.plant.Plant`, and :meth:`run` is that loop on the model.
    ``mode`` chooses the baseline: ``"periodic"`` (observe and re-solve every instant) or
    ``"open_loop"`` (solve once); see also :class:`PeriodicController` and
    :class:`OpenLoopController`.
    """

    def __init__(self, scenario: Scenario, settings: ControllerSettings | None = None, *,
                 backend: str = "python", feasible_sets: FeasibleSets | None = None,
                 cache_dir: str | None = None, mode: str = "self_triggered",
                 K: float | None = None, T_max: int | None = None):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.scenario = scenario
        settings = settings or scenario.controller
        if K is not None or T_max is not None:
            settings = replace(settings, K=settings.K if K is None else float(K),
                               T_max=settings.T_max if T_max is None else int(T_max))
        self.settings = settings
        self.mode = mode
        self.form = scenario.normal_form
        self.geometry = TaskGeometry(self.form)
        needs_sets = mode == "self_triggered" or self.settings.robust_first_step
        if feasible_sets is None and needs_sets:
            feasible_sets = load_or_compute(scenario, cache_dir)
        self.feasible_sets = feasible_sets
        self.backend_name = backend
        system = scenario.system
        self.backend = SafeBackend(make_backend(backend, system.A, system.B, scenario.W),
                                   system.A, system.B, scenario.W)
        # Safety tests read the sets inward (DESIGN.md §3.9); the robust first step aims
        # TARGET_MARGIN inside them.
        self.context = (
            TriggerContext(self.backend, self.geometry, InwardSets(feasible_sets), system.A,
                           system.B, scenario.W)
            if feasible_sets is not None else None
        )
        self.robust = RobustStep(scenario, feasible_sets) if feasible_sets is not None else None
        self.interval_planner = (
            IntervalPlanner(scenario, feasible_sets, self.context)
            if self.settings.interval_aware and self.settings.robust_first_step
            and mode == "self_triggered" and feasible_sets is not None else None
        )
        self.planner_settings = PlannerSettings(
            solver=self.settings.solver, time_limit=self.settings.time_limit,
            gap=self.settings.gap,
        )
        self._state: _RunState | None = None

    def fork(self) -> SelfTriggeredController:
        """A controller sharing this one's feasible sets and caches, with its own run state
        (so two runs can be interleaved)."""
        twin = copy.copy(self)
        system = self.scenario.system
        twin.backend = SafeBackend(self.backend.inner, system.A, system.B, self.scenario.W)
        if self.context is not None:
            twin.context = replace(self.context, backend=twin.backend)
        if self.interval_planner is not None:
            twin.interval_planner = copy.copy(self.interval_planner)
            twin.interval_planner.context = twin.context
        twin._state = None
        return twin

    # ----------------------------------------------------------------- the step-wise interface
    def start(self, x0: np.ndarray) -> Decision:
        """Begin a run at ``t = 0`` with the measurement ``x0``; returns the first decision."""
        x0 = self._checked_state(0, x0)
        self.backend.drain_faults()
        self._state = _RunState(indices=self.form.all_indices)
        faults = self.feasible_sets.faults if self.feasible_sets is not None else []
        if faults:
            self._state.trace.event(0, "numerical_fallback",
                                    f"feasible sets: {len(faults)} failed set operation(s) read "
                                    f"the inner way, first: {faults[0]}")
        return self._decide(0, x0)

    def measure(self, t: int, x: np.ndarray | None) -> Decision:
        """The measurement ``x`` at ``t`` (the last decision's ``next_t``); ``None`` when the
        measurement was lost: the last plan is then applied one more step (event
        ``measurement_dropped``). Returns the next decision."""
        state = self._state
        if state is None:
            raise StmpcError("measure() before start(): call start(x0) first")
        if t != state.next_t:
            raise StmpcError(f"measurement at t = {t}, but the last decision asked for one at "
                             f"t = {state.next_t}")
        if t >= self.form.horizon:
            raise StmpcError(f"the task ends at T = {self.form.horizon}; no decision at t = {t}")
        if x is None:
            return self._dropped(t)
        return self._decide(t, self._checked_state(t, x))

    def can_continue(self, t: int) -> bool:
        """Whether a lost measurement at ``t`` can be bridged (the last plan and belief reach
        past ``t``)."""
        state = self._state
        return (state is not None and state.belief is not None
                and t - state.plan_start < len(state.planned))

    def planned_after(self, t: int) -> np.ndarray:
        """The inputs the current plan applies after ``t`` (``(k, m)``, possibly empty): the
        nominal continuation a plant may look at (the adversarial one does)."""
        state = self._state
        if state is None:
            return np.zeros((0, self.scenario.system.m))
        return state.planned[t + 1 - state.plan_start:]

    def history(self) -> _Trace:
        """What the current run recorded so far (triggers, events, solve times, reasons)."""
        if self._state is None:
            raise StmpcError("no run started")
        return self._state.trace

    def run(self, options: RunOptions | None = None) -> RunResult:
        """Simulate one closed-loop run from ``x0`` over ``0..T`` on the model (a
        :class:`~stmpc.control.plant.LinearPlant` under ``options``)."""
        from stmpc.control.simulate import simulate

        options = options or RunOptions(self.scenario.simulation.disturbance,
                                        self.scenario.simulation.seed)
        scenario = self.scenario
        bias = None if not options.bias else np.asarray(options.bias, dtype=float)
        if options.disturbance == "adversarial":
            plant = AdversarialPlant(scenario, scale=options.scale, bias=bias)
        else:
            plant = LinearPlant(scenario.system, scenario.W, options.disturbance,
                                horizon=self.form.horizon, scale=options.scale, bias=bias)
        x0 = None if options.x0 is None else np.asarray(options.x0, dtype=float)
        return simulate(self, plant, seed=options.seed, x0=x0,
                        drop_measurements=options.drop_measurements)

    def _checked_state(self, t: int, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float).reshape(-1)
        n = self.scenario.system.n
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise StmpcError(f"measurement at t = {t} must be {n} finite numbers "
                             f"({', '.join(self.scenario.state_names)}), got {x!r}")
        return x

    def _decide(self, t: int, x: np.ndarray) -> Decision:
        state = self._state
        trace = state.trace
        first_event = len(trace.events)
        state.indices, state.belief = self._observe(t, x, state.indices, state.belief,
                                                    state.observed)
        planned, feasible = self._plan(t, x, state.indices)
        tau, state.belief = self._interval(t, x, state.indices, planned, feasible)
        if self.interval_planner is not None and feasible:
            planned, tau, state.belief = self._for_interval(t, x, state.indices, planned, tau,
                                                            state.belief)
        state.planned, state.plan_start = planned, t
        self._faults_to_events(t)
        events = tuple(trace.events[first_event:])
        assumed = next((e.detail for e in events if e.kind == "outside_belief"), None)
        state.next_t = t + tau
        self._account(t, x, planned[:tau])
        return Decision(t, planned[:tau].copy(), t + tau, trace.reasons[-1], events,
                        tuple(sorted(state.indices)), assumed, feasible)

    def _dropped(self, t: int) -> Decision:
        state = self._state
        trace = state.trace
        first_event = len(trace.events)
        offset = t - state.plan_start
        if state.belief is None or offset >= len(state.planned):
            raise StmpcError(f"measurement at t = {t} lost, and there is no plan or belief to "
                             "continue with")
        trace.event(t, "measurement_dropped",
                    "no measurement: the last plan is applied one more step")
        u = state.planned[offset]
        self._account(t, state.nominal, np.atleast_2d(u))
        state.belief = predict(state.belief, t, u, self.backend, self.geometry,
                               self.scenario.W, self.scenario.system.B,
                               self.scenario.system.A) if self.context is not None else None
        self._faults_to_events(t)
        state.next_t = t + 1
        return Decision(t, np.atleast_2d(u).copy(), t + 1, "measurement_dropped",
                        tuple(trace.events[first_event:]), tuple(sorted(state.indices)))

    def _account(self, t: int, x: np.ndarray | None, inputs: np.ndarray) -> None:
        """Add the cost of ``inputs`` applied from ``t`` to the run's ``spent`` (the basis of
        ``interval_budget_basis = "run"``). The controller sees no state between triggers, so
        a state cost is counted on the nominal states the inputs lead to from ``x`` (the
        measured state, or after a lost measurement the nominal one); the run's reported
        cost (:class:`~stmpc.control.results.RunResult`) is ``J`` on the realised states."""
        state, cost = self._state, self.scenario.cost
        if not cost.has_state_terms or x is None:
            state.spent += cost.evaluate(inputs)
            return
        state.spent += planner_for(self.scenario).cost_of(t, x, inputs)
        state.nominal = self.scenario.system.simulate(x, inputs)[-1]

    def _faults_to_events(self, t: int) -> None:
        faults = self.backend.drain_faults()
        if self.robust is not None:
            faults += self.robust.faults.drain()
        if self.context is not None and isinstance(self.context.feasible_sets, InwardSets):
            faults += self.context.feasible_sets.faults.drain()
        for fault in faults:
            self._state.trace.event(t, "numerical_fallback", fault)

    # ----------------------------------------------------------------- pieces of a step
    def robust_step_choices(self, t: int, x: np.ndarray, indices: frozenset[int]
                            ) -> list[list[tuple[np.ndarray, np.ndarray]]] | None:
        """DESIGN.md §3.7: ``∨_j (H_j B u ≤ h_j − h_W(H_j) − H_j A x − ε‖H_j‖)`` over the members
        ``{y : H_j y ≤ h_j}`` of ``𝔛_{t+1}^{I'}``, ``I' = update_t(I, x)``, ``ε = TARGET_MARGIN``
        (§3.9); ``None`` when that set is empty."""
        if self.robust is None:
            return None
        rows = self.robust.choices(t, x, self.form.update(indices, x, t))
        return None if rows is None else [rows]

    def lost_subtasks(self, t: int, x: np.ndarray, indices: frozenset[int]) -> list[int]:
        """Sub-tasks of ``I`` that can no longer be met at ``t``: a deadline already passed, a G
        or a pending U' whose hold-region the observed state has left (DESIGN.md §3.8)."""
        lost = []
        for i in sorted(indices):
            sub = self.form.subtasks[i]
            if sub.b < t:
                lost.append(i)
            elif sub.a <= t and not bool(self.form.keep_region(i).holds(x, tol=GEOMETRY_TOL)):
                lost.append(i)
        return lost

    def remaining_from_history(self, observed: dict[int, np.ndarray], t: int) -> frozenset[int]:
        """DESIGN.md §3.4: the remaining set at ``t`` crediting updates only at observed instants
        (expiring G windows end regardless)."""
        indices = self.form.all_indices
        for s in range(t):
            if s in observed:
                indices = self.form.update(indices, observed[s], s)
            else:
                indices = indices - self.form.expiring(indices, s)
        return indices

    def _observe(self, t: int, x: np.ndarray, indices: frozenset[int], belief: Belief | None,
                 observed: dict[int, np.ndarray]) -> tuple[frozenset[int], Belief | None]:
        """Alg. 1 lines 3–4: observe ``x`` at ``t``, refine the belief, settle the remaining set
        (DESIGN.md §3.2, §3.4, §3.8)."""
        trace = self._state.trace
        trace.triggers.append(t)
        observed[t] = x
        if belief is not None:
            piece = refine(belief, x, self.backend)
            if piece is None:
                indices = self.remaining_from_history(observed, t)
                trace.event(t, "outside_belief",
                            "observation in no predicted piece; remaining set recomputed "
                            f"from observations: {sorted(indices)}")
            else:
                indices = piece.indices
        elif t > 0:  # periodic without a belief: every instant is observed
            indices = (self.form.update(indices, observed[t - 1], t - 1) if t - 1 in observed
                       else self.remaining_from_history(observed, t))
        for i in self.lost_subtasks(t, x, indices):
            indices = indices - {i}
            trace.event(t, "violation", f"sub-task {i} can no longer be met")
        trace.remaining.append(tuple(sorted(indices)))
        return indices, belief

    def _plan(self, t: int, x: np.ndarray, indices: frozenset[int]) -> tuple[np.ndarray, bool]:
        """Alg. 1 line 5: Problem 1 with the robust first step when enabled, and the fallbacks
        of DESIGN.md §3.3; returns the inputs to apply from ``t`` and whether they are a
        solution of Problem 1 at ``K``.

        The margin is ``K + TARGET_MARGIN`` so plans land strictly inside (§3.9): a nominal
        plan at margin ``K`` whose belief just touches a set's boundary (``K`` equal to the
        half-width of ``W``) passes the inward safety test. With the
        robust first step, an infeasible Problem 1 is relaxed *keeping* the step
        (:meth:`_relax`); only when no input keeps every successor inside the next feasible set
        (the state is outside the sets: an off-model plant) is it planned without the step.
        """
        settings, trace = self.settings, self._state.trace
        K = settings.K + TARGET_MARGIN
        steps = self.form.horizon - t
        warm = self._state.last_plan  # the previous plan, shifted, seeds the incumbent
        self._state.first_rows = None
        if not settings.robust_first_step or self.robust is None or steps == 0:
            result = self._record(t, plan(self.scenario, t, x, indices, K,
                                          settings=self.planner_settings, warm_start=warm))
            return self._usable_inputs(result, steps), result.feasible
        nxt = self.form.update(indices, x, t)
        choices = self.robust.choices(t, x, nxt)
        self._state.first_rows = choices  # reused by _for_interval
        if choices is None:
            trace.event(t, "robust_step_unavailable",
                        "the next feasible set is empty: the state is outside the sets; "
                        "planned without the robust first step")
            result = self._record(t, plan(self.scenario, t, x, indices, K,
                                          settings=self.planner_settings, warm_start=warm))
            return self._usable_inputs(result, steps), result.feasible
        result = plan(self.scenario, t, x, indices, K, first_input_choices=[choices],
                      settings=self.planner_settings, warm_start=warm)
        if result.feasible and satisfies(result.inputs[0], choices):
            self._record(t, result)
            return self._usable_inputs(result, steps), True
        self._record(t, result, solve_time=False)
        return self._relax(t, x, indices, nxt, choices, result, K), False

    def _relax(self, t: int, x: np.ndarray, indices: frozenset[int], nxt: frozenset[int],
               choices: list, result, K: float) -> np.ndarray:
        """DESIGN.md §3.3 with the robust first step kept, in order: Problem 1 at the largest
        achievable margin ``K' < K`` (when it is positive), the inputs maximising robustness,
        the sets' deepest step (:meth:`RobustStep.deepest`); and only when even that reaches
        no member (``x`` outside the sets), Problem 1 without the robust first step."""
        trace, steps = self._state.trace, self.form.horizon - t
        spent = result.solve_time
        rho = result.max_robustness
        inputs = None
        if result.status == "infeasible" and np.all(np.isfinite(result.inputs)) \
                and satisfies(result.inputs[0], choices):
            inputs = self._usable_inputs(result, steps)
            relaxed = min(K, rho) - max(1e-6, 1e-6 * abs(rho)) if np.isfinite(rho) else -1.0
            if relaxed >= TARGET_MARGIN:
                again = plan(self.scenario, t, x, indices, relaxed, first_input_choices=[choices],
                             settings=self.planner_settings)
                spent += again.solve_time
                if again.feasible and satisfies(again.inputs[0], choices):
                    inputs = self._usable_inputs(again, steps)
                    trace.event(t, "relaxed_margin",
                                f"Problem 1 solved at K = {relaxed:.6g} < {K:.6g} with the "
                                "robust first step")
            else:
                trace.event(t, "relaxed_margin", "the inputs maximising robustness "
                            f"(ρ* = {rho:.6g}) with the robust first step")
        if inputs is None:
            deepest = self.robust.deepest(t, x, nxt)
            if deepest.u is not None and deepest.depth >= -GEOMETRY_TOL:
                inputs = self._usable_inputs(result, steps).copy()
                inputs[0] = deepest.u
                trace.event(t, "deepest_step",
                            "the sets' one-step controller (successors "
                            f"{deepest.depth:.3g} deep in the next feasible set)")
        if inputs is None:
            trace.event(t, "robust_step_infeasible",
                        "no input keeps every successor inside the next feasible set (the "
                        "state is outside the sets); planned without the robust first step")
            again = plan(self.scenario, t, x, indices, K, settings=self.planner_settings)
            spent += again.solve_time
            inputs = self._usable_inputs(again, steps)
        trace.plan_times.append(spent)
        return inputs

    def _record(self, t: int, result, solve_time: bool = True):
        """Record the events of one Problem 1 answer (and its solve time)."""
        trace = self._state.trace
        if solve_time:
            trace.plan_times.append(result.solve_time)
        if result.feasible:
            self._state.last_plan = result
        if result.status == "time_limit":
            trace.event(t, "time_limit", "solver time limit; incumbent used")
        if not result.feasible:
            kind = {"infeasible": "infeasible", "error": "solver_error"}.get(result.status,
                                                                           "no_solution")
            trace.event(t, kind, result.message)
        return result

    def _usable_inputs(self, result, steps: int) -> np.ndarray:
        """The planned inputs, or the centre of ``U`` repeated when the solver gave none."""
        inputs = np.asarray(result.inputs, dtype=float).reshape(-1, self.scenario.system.m)
        if inputs.shape[0] >= steps and np.all(np.isfinite(inputs[:steps])):
            return inputs[:steps]
        lower, upper = ops.bounding_box(self.scenario.U)
        return np.tile((lower + upper) / 2, (steps, 1))

    def _for_interval(self, t: int, x: np.ndarray, indices: frozenset[int],
                      planned: np.ndarray, tau: int, belief: Belief | None
                      ) -> tuple[np.ndarray, int, Belief | None]:
        """DESIGN.md §3.10: a plan within ``(1 + interval_budget)·J*`` that earns a longer
        interval than ``tau``, when :class:`IntervalPlanner` finds one; else the default."""
        trace = self._state.trace
        first = self._state.first_rows  # the robust first step's rows, built by _plan
        default_trigger = self._state.last_trigger
        if first is None or default_trigger is None:
            return planned, tau, belief
        choice = self.interval_planner.choose(
            t, x, indices, self.settings.K + TARGET_MARGIN, first, planned, default_trigger,
            self.settings.interval_budget, self.settings.T_max, self.planner_settings,
            spent=self._state.spent if self.settings.interval_budget_basis == "run" else 0.0)
        if choice.solves:
            trace.plan_times[-1] += choice.solve_time
        if choice.trigger is not None:
            trace.trigger_compute[-1] += choice.trigger_time
        if not choice.accepted:
            return planned, tau, belief
        result = choice.trigger
        trace.reasons[-1] = result.reason
        trace.interval_plans.append(IntervalPlanRecord(t, choice.k, tau, result.tau,
                                                       choice.cost, choice.bound,
                                                       choice.j_star))
        trace.event(t, "interval_plan",
                    f"k = {choice.k}, tau {tau} -> {result.tau}, cost {choice.cost!r} <= "
                    f"bound {choice.bound!r}, J* {choice.j_star!r}")
        return choice.inputs, result.tau, result.belief

    def _interval(self, t: int, x: np.ndarray, indices: frozenset[int], planned: np.ndarray,
                  feasible: bool) -> tuple[int, Belief | None]:
        """Alg. 1 line 6: ``τ`` and the predicted belief at ``t + τ`` for the current mode."""
        T, trace = self.form.horizon, self._state.trace
        self._state.last_trigger = None
        if self.mode == "open_loop":
            trace.reasons.append("open_loop")
            return T - t, None
        if self.mode == "periodic" or not feasible:
            trace.reasons.append("periodic" if self.mode == "periodic" else "infeasible")
            if self.context is None:
                return 1, None
            belief = predict((Piece.observed(x, indices),), t, planned[0], self.backend,
                             self.geometry, self.scenario.W, self.scenario.system.B,
                             self.scenario.system.A)
            if not feasible and self.settings.robust_first_step \
                    and not is_safe(belief, t + 1, self.context):
                trace.event(t, "unsafe_first_step",
                            "the predicted belief at t+1 is not inside the feasible sets; the "
                            "planned input is applied for one step anyway")
            return 1, belief
        result = trigger_time(t, x, indices, planned, self.context, self.settings.T_max, T)
        self._state.last_trigger = result
        trace.trigger_compute.append(result.elapsed)
        trace.reasons.append(result.reason)
        if result.reason in ("unsafe", "numerical") and result.unsafe_at == 1:
            trace.event(t, "unsafe_first_step",
                        "the predicted belief at t+1 is not inside the feasible sets; the "
                        "planned input is applied for one step anyway")
        return result.tau, result.belief


@dataclass
class _RunState:
    """The controller's memory within one run (what :meth:`SelfTriggeredController.measure`
    needs from the decisions before)."""

    indices: frozenset[int]
    trace: _Trace = field(default_factory=lambda: _Trace())
    belief: Belief | None = None
    observed: dict[int, np.ndarray] = field(default_factory=dict)
    planned: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    plan_start: int = 0
    next_t: int = 0
    last_trigger: TriggerResult | None = None
    last_plan: PlanResult | None = None
    first_rows: list | None = None  # the robust first step's rows at the last trigger
    spent: float = 0.0
    nominal: np.ndarray | None = None  # nominal state at next_t (state costs only)


@dataclass(frozen=True)
class IntervalPlanRecord:
    """One trigger at which the interval-aware plan was applied (DESIGN.md §3.10): instant
    ``t``, the steps ``k`` its targets cover, the default interval ``tau_default`` and the
    realised ``tau``, its ``cost``, the budget ``bound`` (``(1 + ε)·J*``, or ``(1 + ε)·(c + J*)
    − c`` relative to the run) and Problem 1's optimum ``j_star``."""

    t: int
    k: int
    tau_default: int
    tau: int
    cost: float
    bound: float
    j_star: float


class _Trace:
    """What one run records as it goes (turned into a :class:`RunResult` at the end)."""

    def __init__(self) -> None:
        self.triggers: list[int] = []
        self.events: list[Event] = []
        self.plan_times: list[float] = []
        self.trigger_compute: list[float] = []
        self.reasons: list[str] = []
        self.remaining: list[tuple[int, ...]] = []
        self.interval_plans: list[IntervalPlanRecord] = []

    def event(self, t: int, kind: str, detail: str = "") -> None:
        """Record an :class:`~stmpc.control.results.Event`."""
        self.events.append(Event(t, kind, detail))


class PeriodicController(SelfTriggeredController):
    """The periodic baseline: observe and re-solve Problem 1 at every instant (``τ = 1``)."""

    def __init__(self, scenario: Scenario, settings: ControllerSettings | None = None, **kw):
        super().__init__(scenario, settings, mode="periodic", **kw)


class OpenLoopController(SelfTriggeredController):
    """The open-loop baseline: solve Problem 1 once at ``t = 0`` and never observe again."""

    def __init__(self, scenario: Scenario, settings: ControllerSettings | None = None, **kw):
        super().__init__(scenario, settings, mode="open_loop", **kw)


def controller_for_mode(mode: str, scenario: Scenario, settings: ControllerSettings | None = None,
                        **kw) -> SelfTriggeredController:
    """The controller of ``mode`` (``self_triggered``, ``periodic`` or ``open_loop``)."""
    classes = {"self_triggered": SelfTriggeredController, "periodic": PeriodicController,
               "open_loop": OpenLoopController}
    if mode not in classes:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return classes[mode](scenario, settings, **kw)
