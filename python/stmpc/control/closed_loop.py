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

``mode``: ``"self_triggered"`` (Algorithm 1), ``"periodic"`` (observe and re-solve at every
instant) or ``"open_loop"`` (solve once at 0, never observe again). The ``adversarial``
disturbance is chosen step by step from the plant's own remaining set (:meth:`_adversarial`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from stmpc.control.plant import (
    adversarial_disturbance,
    disturbance_vertices,
    sample_disturbances,
)
from stmpc.control.results import Event, RunResult
from stmpc.control.robust_step import InwardSets, RobustStep, satisfies
from stmpc.experiments.scenario import ControllerSettings, Scenario
from stmpc.geometry import ops
from stmpc.planning import PlannerSettings, plan
from stmpc.reach.backends import make_backend
from stmpc.reach.belief import Belief, Piece, predict, refine
from stmpc.reach.feasible_sets import FeasibleSets, load_or_compute
from stmpc.reach.safe_backend import SafeBackend
from stmpc.reach.task_geometry import TaskGeometry
from stmpc.semantics.robustness import task_robustness, task_robustness_batch
from stmpc.tolerances import GEOMETRY_TOL, TARGET_MARGIN
from stmpc.trigger.procedure import TriggerContext, is_safe, trigger_time

MODES = ("self_triggered", "periodic", "open_loop")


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

    @property
    def on_model(self) -> bool:
        """Whether the plant is the model (disturbances in ``W``, every measurement arrives)."""
        return self.scale == 1.0 and not self.bias and not self.drop_measurements


class SelfTriggeredController:
    """Algorithm 1 for one scenario and one set of controller settings.

    Construction computes (or loads from the cache) the robust feasible sets and prepares the
    set backend; :meth:`run` then simulates closed-loop runs.
    """

    def __init__(self, scenario: Scenario, settings: ControllerSettings | None = None, *,
                 backend: str = "python", feasible_sets: FeasibleSets | None = None,
                 cache_dir: str | None = None, mode: str = "self_triggered"):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        self.scenario = scenario
        self.settings = settings or scenario.controller
        self.mode = mode
        self.form = scenario.normal_form
        self.geometry = TaskGeometry(self.form)
        needs_sets = mode == "self_triggered" or self.settings.robust_first_step
        if feasible_sets is None and needs_sets:
            feasible_sets = load_or_compute(scenario, cache_dir)
        self.feasible_sets = feasible_sets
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
        self.planner_settings = PlannerSettings(
            solver=self.settings.solver, time_limit=self.settings.time_limit,
            gap=self.settings.gap,
        )
        self._trace = _Trace()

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

    # ----------------------------------------------------------------- one run
    def run(self, options: RunOptions | None = None) -> RunResult:
        """Simulate one closed-loop run from ``x0`` over ``0..T``."""
        options = options or RunOptions(self.scenario.simulation.disturbance,
                                        self.scenario.simulation.seed)
        start = time.perf_counter()
        scenario, form = self.scenario, self.form
        T, system = form.horizon, scenario.system
        rng = np.random.default_rng(options.seed)
        adversary = options.disturbance == "adversarial"
        if adversary:
            candidates = options.scale * disturbance_vertices(scenario.W)
            disturbances = np.zeros((T, system.n))
        else:
            disturbances = options.scale * sample_disturbances(scenario.W, options.disturbance,
                                                               T, rng)
        if options.bias:
            bias = np.asarray(options.bias, dtype=float)
            disturbances = disturbances + bias
            if adversary:
                candidates = candidates + bias
        true_indices = form.all_indices  # the plant's own remaining set (adversarial only)
        drops = set(options.drop_measurements) - {0}
        x = np.asarray(scenario.x0 if options.x0 is None else options.x0, dtype=float)
        if x.shape != (system.n,):
            raise ValueError(f"x0 must have {system.n} entries, got {x.shape}")
        states, inputs = [x], []
        self._trace = _Trace()
        trace = self._trace
        self.backend.drain_faults()
        indices = form.all_indices
        belief: Belief | None = None
        observed: dict[int, np.ndarray] = {}
        planned, plan_start = np.zeros((0, system.m)), 0
        t, tau = 0, 0
        while t < T:
            if t in drops and belief is not None and t - plan_start < len(planned):
                trace.event(t, "measurement_dropped",
                            "no measurement: the last plan is applied one more step")
                u = planned[t - plan_start]
                belief = predict(belief, t, u, self.backend, self.geometry, scenario.W,
                                 system.B, system.A) if self.context is not None else None
                tau = 1
            else:
                indices, belief = self._observe(t, x, indices, belief, observed, states)
                planned, feasible = self._plan(t, x, indices)
                plan_start = t
                tau, belief = self._interval(t, x, indices, planned, feasible)
            for k in range(tau):
                u = planned[t + k - plan_start]
                inputs.append(u)
                if adversary:
                    disturbances[t + k] = self._adversarial(
                        t + k, x, u, true_indices, states, planned[t + k - plan_start + 1:],
                        candidates)
                    true_indices = form.update(true_indices, x, t + k)
                x = system.step(x, u, disturbances[t + k])
                states.append(x)
            for fault in self.backend.drain_faults():
                trace.event(t, "numerical_fallback", fault)
            t += tau
        states_arr = np.array(states)
        inputs_arr = np.array(inputs).reshape(T, system.m)
        rho = task_robustness(scenario.task, states_arr)
        return RunResult(
            seed=options.seed, mode=self.mode, states=states_arr, inputs=inputs_arr,
            disturbances=disturbances, trigger_times=tuple(trace.triggers),
            cost=scenario.cost.evaluate(inputs_arr), robustness=float(rho),
            events=tuple(trace.events), plan_times=tuple(trace.plan_times),
            trigger_compute=tuple(trace.trigger_compute), stop_reasons=tuple(trace.reasons),
            remaining_sets=tuple(trace.remaining), wall_time=time.perf_counter() - start,
        )

    def _adversarial(self, t: int, x: np.ndarray, u: np.ndarray, indices: frozenset[int],
                     states: list[np.ndarray], rest: np.ndarray, candidates: np.ndarray
                     ) -> np.ndarray:
        """The ``adversarial`` disturbance at ``t`` (:mod:`stmpc.control.plant`): the vertex of
        ``W`` putting ``x_{t+1}`` least deep in ``𝔛_{t+1}^{I'}`` (``I'`` the plant's own
        remaining set after ``x_t``), ties by the lowest task robustness of the states so far,
        ``x_{t+1}`` and the nominal continuation under the planned inputs ``rest``."""
        system, task = self.scenario.system, self.scenario.task
        nominal = system.A @ x + system.B @ u
        nxt = self.form.update(indices, x, t)
        past = np.array(states)

        def depth_of(ws: np.ndarray) -> np.ndarray:
            if self.robust is None:
                return np.zeros(len(ws))
            return self.robust.depths(t + 1, nominal + ws, nxt)

        def robustness_of(ws: np.ndarray) -> np.ndarray:
            paths = [nominal + ws]  # (j, n) per instant, w = 0 after this step
            for v in rest:
                paths.append(paths[-1] @ system.A.T + system.B @ v)
            future = np.stack(paths, axis=1)
            whole = np.concatenate([np.broadcast_to(past, (len(ws),) + past.shape), future],
                                   axis=1)
            return task_robustness_batch(task, whole)

        return adversarial_disturbance(candidates, depth_of, robustness_of)

    def _observe(self, t: int, x: np.ndarray, indices: frozenset[int], belief: Belief | None,
                 observed: dict[int, np.ndarray], states: list[np.ndarray]
                 ) -> tuple[frozenset[int], Belief | None]:
        """Alg. 1 lines 3–4: observe ``x`` at ``t``, refine the belief, settle the remaining set
        (DESIGN.md §3.2, §3.4, §3.8)."""
        trace = self._trace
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
            indices = self.form.update(indices, states[-2], t - 1)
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
        settings, trace = self.settings, self._trace
        K = settings.K + TARGET_MARGIN
        steps = self.form.horizon - t
        if not settings.robust_first_step or self.robust is None or steps == 0:
            result = self._record(t, plan(self.scenario, t, x, indices, K,
                                          settings=self.planner_settings))
            return self._usable_inputs(result, steps), result.feasible
        nxt = self.form.update(indices, x, t)
        choices = self.robust.choices(t, x, nxt)
        if choices is None:
            trace.event(t, "robust_step_unavailable",
                        "the next feasible set is empty: the state is outside the sets; "
                        "planned without the robust first step")
            result = self._record(t, plan(self.scenario, t, x, indices, K,
                                          settings=self.planner_settings))
            return self._usable_inputs(result, steps), result.feasible
        result = plan(self.scenario, t, x, indices, K, first_input_choices=[choices],
                      settings=self.planner_settings)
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
        trace, steps = self._trace, self.form.horizon - t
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
        trace = self._trace
        if solve_time:
            trace.plan_times.append(result.solve_time)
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

    def _interval(self, t: int, x: np.ndarray, indices: frozenset[int], planned: np.ndarray,
                  feasible: bool) -> tuple[int, Belief | None]:
        """Alg. 1 line 6: ``τ`` and the predicted belief at ``t + τ`` for the current mode."""
        T, trace = self.form.horizon, self._trace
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
        trace.trigger_compute.append(result.elapsed)
        trace.reasons.append(result.reason)
        if result.reason in ("unsafe", "numerical") and result.unsafe_at == 1:
            trace.event(t, "unsafe_first_step",
                        "the predicted belief at t+1 is not inside the feasible sets; the "
                        "planned input is applied for one step anyway")
        return result.tau, result.belief


class _Trace:
    """What one run records as it goes (turned into a :class:`RunResult` at the end)."""

    def __init__(self) -> None:
        self.triggers: list[int] = []
        self.events: list[Event] = []
        self.plan_times: list[float] = []
        self.trigger_compute: list[float] = []
        self.reasons: list[str] = []
        self.remaining: list[tuple[int, ...]] = []

    def event(self, t: int, kind: str, detail: str = "") -> None:
        """Record an :class:`~stmpc.control.results.Event`."""
        self.events.append(Event(t, kind, detail))


def run_many(scenario: Scenario, seeds: list[int], *, settings: ControllerSettings | None = None,
             disturbance: str = "uniform", mode: str = "self_triggered", backend: str = "python",
             cache_dir: str | None = None, progress=None) -> list[RunResult]:
    """Runs for each seed with one controller (feasible sets computed or loaded once)."""
    controller = SelfTriggeredController(scenario, settings, backend=backend, mode=mode,
                                         cache_dir=cache_dir)
    out = []
    for seed in seeds:
        out.append(controller.run(RunOptions(disturbance, seed)))
        if progress is not None:
            progress(1)
    return out
