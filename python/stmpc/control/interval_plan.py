"""Plan for the interval: among the plans of Problem 1 within a cost budget, one that earns a
longer trigger interval (``ControllerSettings.interval_aware``, DESIGN.md §3.10).

At a trigger ``(t, x, I)`` the default controller solves Problem 1 with the robust first step
(optimum ``J*``, inputs ``u*``) and the trigger procedure gives ``τ*``. When ``τ* <
k_max = min(T_max, T − t)``, :class:`IntervalPlanner` looks for a plan that *guarantees* a
longer interval, by a sufficient condition of safety written as state targets
(:mod:`stmpc.planning.state_targets`): for ``j = 1..k``

    x̂_{t+j} ⊕ E_j ⊆ one member of 𝔛_{t+j}^{I_j} (ε = TARGET_MARGIN deep),   E_j = ⊕_{i<j} A^i W,

where ``x̂`` are the nominal states and ``I_j`` the remaining set predicted along the window:
``I_1 = update_t(I, x)``, then expiring G windows end, and a pending U' is credited at one
instant ``s`` only, with the target ``x̂_s ⊕ E_{s−t} ⊆`` its witness region added (so every
state the plant can reach at ``s`` is credited): ``s`` is the first instant of its window at
which the default plan's nominal state satisfies the witness region, moved earlier to the last
instant at which the shrunk region is not empty (the spread of ``E_j`` grows with ``j``); a U'
the default does not reach inside the window is credited at that last instant when its deadline
falls inside the window (else never). The belief the trigger procedure predicts is
contained in ``x̂_{t+j} ⊕ E_j``; with every piece's remaining set ``J ⊆ I_j`` the sets' monotone
closure (``J ⊆ I ⇒ 𝔛^I ⊆ 𝔛^J``, DESIGN.md §3.9) makes the targets imply safety at every step.
The planner solves Problem 1 plus the targets for ``k`` (its minimal cost ``J_k``; the targets
are nested in ``k``, so ``J_k`` grows with ``k``) and accepts ``k`` when, relative to the run's
projected cost, ``c + J_k ≤ (1 + ε)·(c + J*)`` with ``c`` the cost the run has applied before
``t`` (``interval_budget_basis = "run"``, the default: a trigger whose remaining cost is small
then has the run's budget, not a fraction of that small remainder), or ``J_k ≤ (1 + ε)·J*``
(``"plan"``): ``k = k_max`` first, then a bisection over ``τ* + 1 … k_max − 1`` for the largest
``k`` within budget (at most ``1 + ⌈log₂(k_max − τ* − 1)⌉`` extra solves).

Before the state targets, the *sequence targets* of :mod:`stmpc.control.interval_bound` are
tried at ``k_max``: X, the G sub-tasks and the witness of every U' whose deadline falls inside
the interval, imposed on the constant disturbance sequences at the vertices of ``W`` (inflated
by :data:`SEQUENCE_INFLATIONS`), each sequence with its own witness instant. They are necessary
for the interval, not sufficient (the judge decides), and unlike the state targets they let
the disturbance tube sweep through a region narrower than itself — the drone's ``F[0,8]`` from
``t = 0``, whose 8-step spread (±1.1) exceeds the region (±1). The trigger procedure stays the
judge of every candidate: the one with the longest realised interval (then the cheaper) is kept
when that interval exceeds ``τ*``; otherwise the default plan is applied.

The guarantee is unchanged: every candidate is a solution of Problem 1 at ``K`` *with* the robust
first step (the step's disjunction is always among the constraints, checked again on the
answer), so recursive feasibility (DESIGN.md §3.7) holds as for the default controller; and the
interval applied is the trigger procedure's. A cost ``J* = 0`` leaves a budget of ``0``.

Less work, the same plans. A candidate whose inputs equal a judged plan's (the default's, when
the targets do not bind, or an earlier candidate's) takes that plan's answer; a target family
the default plan already meets is not solved (the default is an optimum of it, and its interval
is ``τ*``); a sequence-target plan that :mod:`stmpc.control.interval_screen` proves unsafe
before ``k_max`` is judged only if its bound on the interval could still win
(:func:`best_sequence`); candidates are judged with the top-down determinacy test; when the
state targets at ``k_max`` are out of budget the smallest ``k`` is tried before the bisection;
and the answer at a repeated trigger (every run of a sweep starts from the same ``x0``) is
remembered (:meth:`IntervalPlanner.choose`).

Alternatives considered. (a) A weighted cost ``J + λ·(samples)`` in one mixed-integer problem:
the interval is the trigger procedure's output, not a function the solver can see, and ``λ``
has no unit a user can choose; the budget ``ε`` does. (b) Re-running the trigger procedure on
perturbations of ``u*`` (sampling or a local search): no guarantee of finding a longer interval,
and each try costs a full belief prediction. (c) Robust tubes with an ancillary feedback: the
plant runs open loop between triggers, so there is no feedback to tighten with. (d) Targets
without the credit instant (nothing credited inside the window): sound, but a U' whose
deadline falls inside the window empties ``𝔛^{I_j}`` and caps ``k`` at the deadline. The state
targets are the direct extension of the robust first step to ``k`` steps, reuse the planner's
disjunctions, and are exact for the belief's outer box of a single piece; we chose them.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np

from stmpc.control.interval_bound import sequence_targets
from stmpc.control.interval_screen import IntervalScreen
from stmpc.control.robust_step import FirstInputRows, satisfies
from stmpc.geometry import ops
from stmpc.planning import PlannerSettings, plan
from stmpc.planning.planner import planner_for
from stmpc.planning.state_targets import shrunk_by_reach, target_rows
from stmpc.reach.feasible_sets import FeasibleSets
from stmpc.reach.task_geometry import region_polytopes
from stmpc.reach.trigger import TriggerContext, TriggerResult, trigger_time
from stmpc.tolerances import TARGET_MARGIN


@dataclass(frozen=True, eq=False)
class IntervalChoice:
    """What :meth:`IntervalPlanner.choose` found at one trigger.

    ``inputs`` ``(T − t, m)`` and ``trigger`` (its trigger procedure's answer) are the plan to
    apply when ``accepted`` (else ``None``); ``k``: the number of steps the accepted plan's targets
    cover; ``cost`` its cost, ``bound`` the budget and ``j_star`` Problem 1's optimum
    ``J*``; ``solves``: the extra
    Problem 1 solves; ``solve_time`` and ``trigger_time`` (s) what they and the extra trigger
    procedures took.
    """

    accepted: bool
    inputs: np.ndarray | None
    trigger: TriggerResult | None
    k: int
    cost: float
    bound: float
    solves: int
    solve_time: float
    trigger_time: float
    j_star: float = float("nan")


#: Inflations of ``W``'s vertices tried by the sequence targets, in order (module docstring).
SEQUENCE_INFLATIONS = (1.02, 1.1)

#: How many answers of :meth:`IntervalPlanner.choose` are kept for repeated triggers.
CHOICE_MEMO_SIZE = 64


@dataclass
class _Search:
    """The work of one :meth:`IntervalPlanner.choose` call: the extra solves and their time,
    the trigger procedures' time, and the plans already judged, each with its trigger
    procedure's answer (the default plan's first). The trigger procedure is a function of
    ``(t, x, I, inputs)``, so a candidate whose inputs equal a judged plan's *exactly* takes
    that plan's answer instead of a second belief prediction. ``repeatable``: no solve hit its
    time limit (the answer does not depend on the machine's speed)."""

    judged: list[tuple[np.ndarray, TriggerResult]]
    solves: int = 0
    solve_time: float = 0.0
    judge_time: float = 0.0
    repeatable: bool = True
    reused: int = 0

    def solved(self, result) -> None:
        """Count one Problem 1 solve."""
        self.solves += 1
        self.solve_time += result.solve_time
        if result.status == "time_limit":
            self.repeatable = False


@dataclass
class _SequenceCandidate:
    """A sequence-target plan within budget: its Problem 1 answer, inputs ``(T − t, m)``, its
    trigger procedure's answer (``None`` until judged) and a bound ``tau_at_most`` on its
    interval (the interval itself once judged)."""

    result: object
    inputs: np.ndarray
    trigger: TriggerResult | None
    tau_at_most: int


def best_sequence(sequence: list[_SequenceCandidate], tau0: int, state_tau: int | None,
                  judge) -> _SequenceCandidate | None:
    """The sequence candidate :meth:`IntervalPlanner.choose` compares with the state
    candidate (interval ``state_tau``, ``None`` without one): the first with the longest
    interval, as if every one had been judged. One not judged yet (the screen's bound
    ``tau_at_most`` only) is judged here (``judge(inputs)``) unless its bound is at most ``τ*``
    or below ``state_tau``: it can then neither be applied nor change which plan is."""
    best = None
    for candidate in sequence:
        if candidate.trigger is None:
            if candidate.tau_at_most <= tau0 or (state_tau is not None
                                                 and candidate.tau_at_most < state_tau):
                continue
            candidate.trigger = judge(candidate.inputs)
            candidate.tau_at_most = candidate.trigger.tau
        if best is None or candidate.trigger.tau > best.trigger.tau:
            best = candidate
    return best


def holds(choices: list[FirstInputRows], inputs: np.ndarray) -> bool:
    """Whether ``inputs`` ``(T − t, m)`` meet every disjunction of ``choices`` (rows ``G u ≤ g``
    on the first inputs, :func:`stmpc.planning.plan`'s ``first_input_choices``) exactly."""
    u = np.asarray(inputs, dtype=float).reshape(-1)
    return all(any(bool(np.all(G @ u[:G.shape[1]] <= g)) for G, g in disjunction)
               for disjunction in choices)


class IntervalPlanner:
    """State targets, sequence targets and the search over ``k`` for one scenario and its
    feasible sets."""

    def __init__(self, scenario, feasible_sets: FeasibleSets, context: TriggerContext,
                 margin: float = TARGET_MARGIN):
        self.scenario = scenario
        self._vertices = [np.asarray(v, dtype=float) for v in ops.vertices(scenario.W)]
        self.form = scenario.normal_form
        self.sets = feasible_sets
        self.context = context
        self.margin = float(margin)
        self.screen = IntervalScreen(context)
        self._members: dict[tuple[int, frozenset[int], int], list] = {}
        self._witness: dict[tuple[int, int], list] = {}
        # shared by the forks of a controller (runs from the same x0 repeat their first
        # trigger); the lock keeps interleaved runs in threads from evicting at once
        self._choices: OrderedDict[tuple, IntervalChoice] = OrderedDict()
        self._choices_lock = threading.Lock()

    # ----------------------------------------------------------------- shrunk sets (cached)
    def members(self, s: int, indices: frozenset[int], j: int) -> list:
        """Members of ``𝔛_s^I`` shrunk by ``E_j`` and :attr:`margin` (cached per ``(s, I, j)``)."""
        key = (s, frozenset(indices), j)
        if key not in self._members:
            sys = self.scenario.system
            self._members[key] = shrunk_by_reach(self.sets.get(s, key[1]), sys.A,
                                                 self.scenario.W, j, self.margin)
        return self._members[key]

    def witness(self, i: int, j: int) -> list:
        """The polytopes of U' ``i``'s witness region shrunk by ``E_j`` (cached)."""
        key = (i, j)
        if key not in self._witness:
            sys = self.scenario.system
            self._witness[key] = shrunk_by_reach(
                region_polytopes(self.form.witness_region(i)), sys.A, self.scenario.W, j,
                self.margin)
        return self._witness[key]

    # ----------------------------------------------------------------- the window's targets
    def targets(self, t: int, x: np.ndarray, indices: frozenset[int], default: np.ndarray,
                k_max: int) -> list[list[list[tuple[int, object]]]]:
        """For ``j = 1..k_max`` (index ``j − 1``), the targets of step ``j`` as a list of
        disjunctions, each a list of ``(j, polytope)`` (at ``j = 1`` only a credit's: the
        members of ``𝔛_{t+1}`` are the robust first step's); the list stops early at the first
        ``j`` with an empty target (no ``k ≥ j`` can be planned)."""
        form = self.form
        dyn = planner_for(self.scenario).dynamics(t)
        nominal = dyn.states(x, np.asarray(default, dtype=float).reshape(-1))
        current = form.update(indices, x, t)  # I_1
        credit: dict[int, int] = {}
        for i in current:
            sub = form.subtasks[i]
            if sub.kind != "U":
                continue
            region = form.witness_region(i)
            window = range(max(sub.a, t + 1), min(sub.b, t + k_max) + 1)
            possible = [s for s in window if self.witness(i, s - t)]
            hit = next((s for s in window if bool(region.holds(nominal[s - t], tol=0.0))), None)
            if not possible:
                continue
            if hit is not None:
                credit[i] = min(hit, possible[-1])
            elif sub.b <= t + k_max:  # its deadline falls inside the window: credit it anyway
                credit[i] = possible[-1]
        out: list[list[list[tuple[int, object]]]] = []
        for j in range(1, k_max + 1):
            s = t + j
            step: list[list[tuple[int, object]]] = []
            if j >= 2:
                members = self.members(s, current, j)
                if not members:
                    break
                step.append([(j, S) for S in members])
            for i, at in credit.items():
                if at == s:
                    shrunk = self.witness(i, j)
                    if not shrunk:
                        return out
                    step.append([(j, S) for S in shrunk])
            out.append(step)
            # update_s on the window: credited U' and expiring G windows leave I
            current = frozenset(i for i in current if credit.get(i) != s) - \
                form.expiring(current, s)
        return out

    # ----------------------------------------------------------------- judging a candidate
    @staticmethod
    def known(inputs: np.ndarray, search: _Search) -> TriggerResult | None:
        """The answer of a judged plan whose inputs equal ``inputs`` exactly, or ``None``."""
        for plan_inputs, result in search.judged:
            if plan_inputs.shape == inputs.shape and np.array_equal(plan_inputs, inputs):
                search.reused += 1
                return result
        return None

    def judge(self, t: int, x: np.ndarray, indices: frozenset[int], inputs: np.ndarray,
              T_max: int, search: _Search) -> TriggerResult:
        """The trigger procedure's answer for ``inputs`` ``(T − t, m)``: a judged plan's when
        the inputs equal it exactly (:class:`_Search`), else a new one (timed, remembered)."""
        result = self.known(inputs, search)
        if result is not None:
            return result
        start = time.perf_counter()
        result = trigger_time(t, x, indices, inputs, self.context, T_max, self.form.horizon,
                              top_down=True)
        search.judge_time += time.perf_counter() - start
        search.judged.append((inputs, result))
        return result

    # ----------------------------------------------------------------- sequence targets
    def sequence_plan(self, t: int, x: np.ndarray, indices: frozenset[int], K: float,
                      first: FirstInputRows, k: int, bound: float, settings: PlannerSettings,
                      T_max: int, search: _Search, default: np.ndarray | None = None
                      ) -> list[_SequenceCandidate]:
        """Problem 1 with the robust first step and the sequence targets of
        :mod:`stmpc.control.interval_bound` for ``τ ≥ k`` (``W``'s vertices inflated by each
        of :data:`SEQUENCE_INFLATIONS` in turn), each plan within ``bound`` judged by the
        trigger procedure until one's interval reaches ``k``. A plan the screen
        (:mod:`stmpc.control.interval_screen`) proves short of ``k`` is not judged yet: its
        candidate carries the screen's bound on its interval instead, for :meth:`choose` to
        judge only if it could still win. When the ``default`` plan (Problem 1's optimum, its
        interval below ``k``) meets an inflation's targets it is an optimum of that problem too:
        that inflation is neither solved nor judged. Returns the candidates in order; the work
        is counted in ``search``."""
        T = self.form.horizon
        out: list[_SequenceCandidate] = []
        tol = 1e-9 * max(1.0, abs(bound))
        for inflation in SEQUENCE_INFLATIONS:
            targets = sequence_targets(self.scenario, t, x, indices, k,
                                       sequences=[inflation * v for v in self._vertices],
                                       margin=self.margin, nominal=False)
            if default is not None and holds(targets.choices(), default):
                continue  # the default's plan, interval < k: the next inflation
            result = plan(self.scenario, t, x, indices, K,
                          first_input_choices=[first] + targets.choices(), settings=settings)
            search.solved(result)
            if not (result.feasible and satisfies(result.inputs[0], first)
                    and result.cost <= bound + tol):
                break  # a larger inflation only costs more
            inputs = np.asarray(result.inputs, dtype=float)[:T - t]
            judged = self.known(inputs, search)
            if judged is None:
                start = time.perf_counter()
                unsafe = self.screen.unsafe_step(t, x, indices, inputs, k)
                search.judge_time += time.perf_counter() - start
                if unsafe is not None:  # τ ≤ unsafe − 1 < k
                    out.append(_SequenceCandidate(result, inputs, None, max(1, unsafe - 1)))
                    continue
                judged = self.judge(t, x, indices, inputs, T_max, search)
            out.append(_SequenceCandidate(result, inputs, judged, judged.tau))
            if judged.tau >= k:
                break
        return out

    # ----------------------------------------------------------------- the search over k
    def choose(self, t: int, x: np.ndarray, indices: frozenset[int], K: float,
               first: FirstInputRows, default: np.ndarray, default_trigger: TriggerResult,
               budget: float, T_max: int, settings: PlannerSettings, spent: float = 0.0
               ) -> IntervalChoice:
        """The longest-interval plan within ``(1 + budget)·J*`` (module docstring), or a
        not-accepted :class:`IntervalChoice` when none beats ``default_trigger.tau``.

        ``spent``: the cost the run has applied before ``t`` when the budget is relative to the
        run's projected cost (``spent + J_k ≤ (1 + budget)·(spent + J*)``); ``0`` for the plan.

        The answer is a function of the arguments (``first`` and ``default_trigger`` follow
        from the others), so it is remembered for the last :data:`CHOICE_MEMO_SIZE` triggers
        and a repeated one — every run of a sweep starts from the same ``x0`` — takes it
        without a solve (``solves``, ``solve_time`` and ``trigger_time`` then ``0``). Not
        remembered: an answer with a solver time limit, or with a failed set operation (the
        closed loop reports those as events of the trigger where they happened)."""
        default = np.asarray(default, dtype=float)
        key = (t, np.asarray(x, dtype=float).tobytes(), frozenset(indices), float(K),
               default.shape, default.tobytes(), float(budget), int(T_max), settings,
               float(spent))
        with self._choices_lock:
            known = self._choices.get(key)
            if known is not None:
                self._choices.move_to_end(key)
        if known is not None:
            return replace(known, inputs=None if known.inputs is None else known.inputs.copy(),
                           solves=0, solve_time=0.0, trigger_time=0.0)
        faults = len(getattr(self.context.backend, "faults", ()))
        search = _Search(judged=[(default, default_trigger)])
        choice = self._search(t, x, indices, K, first, default, default_trigger, budget,
                              T_max, settings, spent, search)
        if search.repeatable and len(getattr(self.context.backend, "faults", ())) == faults:
            with self._choices_lock:
                self._choices[key] = choice
                while len(self._choices) > CHOICE_MEMO_SIZE:
                    self._choices.popitem(last=False)
        return choice

    def _search(self, t: int, x: np.ndarray, indices: frozenset[int], K: float,
                first: FirstInputRows, default: np.ndarray, default_trigger: TriggerResult,
                budget: float, T_max: int, settings: PlannerSettings, spent: float,
                search: _Search) -> IntervalChoice:
        """:meth:`choose` without the memo."""
        T = self.form.horizon
        k_max = min(T_max, T - t)
        tau0 = default_trigger.tau
        J_star = planner_for(self.scenario).cost_of(t, x, default)
        bound = (1.0 + budget) * (spent + J_star) - spent
        if tau0 >= k_max:
            return IntervalChoice(False, None, None, tau0, J_star, bound, 0, 0.0, 0.0, J_star)
        steps = self.targets(t, x, indices, default, k_max)
        k_top = min(k_max, len(steps))
        dyn = planner_for(self.scenario).dynamics(t)
        tol = 1e-9 * max(1.0, abs(bound))
        # sequence targets first: accepted at once when they earn k_max
        sequence = self.sequence_plan(t, x, indices, K, first, k_max, bound, settings, T_max,
                                      search, default)
        if sequence and sequence[-1].trigger is not None and \
                sequence[-1].trigger.tau >= k_max:  # the others are shorter: judged or not
            last = sequence[-1]
            return self._chosen(t, (last.trigger.tau, -float(last.result.cost), k_max,
                                    last.result, last.trigger), bound, search, J_star)

        def rows(k: int) -> list[FirstInputRows]:
            choices = [first]
            for step in steps[:k]:
                for disjunction in step:
                    choices.append([row for j, S in disjunction
                                    for row in target_rows(dyn, x, j, [S])])
            return choices

        def attempt(k: int, choices: list[FirstInputRows] | None = None):
            result = plan(self.scenario, t, x, indices, K,
                          first_input_choices=choices or rows(k), settings=settings)
            search.solved(result)
            ok = (result.feasible and satisfies(result.inputs[0], first)
                  and result.cost <= bound + tol)
            return result if ok else None

        # state targets: k_max first, then the largest k within budget by bisection (J_k grows
        # with k, so when the smallest k is out of budget every k is: it is tried first). When
        # the default plan meets the targets at k_max it is their optimum: no candidate.
        found, found_k = None, 0
        top_rows = rows(k_top) if k_top > tau0 else []
        if top_rows and not holds(top_rows[1:], default):
            found, found_k = attempt(k_top, top_rows), k_top
            if found is None:
                lo, hi = tau0 + 1, k_top - 1
                if lo < hi:
                    result = attempt(lo)
                    if result is None:
                        hi = lo - 1
                    else:
                        found, found_k, lo = result, lo, lo + 1
                while lo <= hi:
                    mid = (lo + hi + 1) // 2
                    result = attempt(mid)
                    if result is not None:
                        found, found_k, lo = result, mid, mid + 1
                    else:
                        hi = mid - 1
        state = None
        if found is not None:
            inputs = np.asarray(found.inputs, dtype=float)[:T - t]
            judged_result = self.judge(t, x, indices, inputs, T_max, search)
            if judged_result.tau > tau0:
                state = (judged_result.tau, -float(found.cost), found_k, found, judged_result)
        best = best_sequence(sequence, tau0, None if state is None else state[0],
                             lambda inputs: self.judge(t, x, indices, inputs, T_max, search))
        candidates = []  # the sequence candidate first: it wins a tie
        if best is not None and best.trigger.tau > tau0:
            candidates.append((best.trigger.tau, -float(best.result.cost), k_max, best.result,
                               best.trigger))
        if state is not None:
            candidates.append(state)
        if not candidates:
            return IntervalChoice(False, None, None, tau0, J_star, bound, search.solves,
                                  search.solve_time, search.judge_time, J_star)
        return self._chosen(t, max(candidates, key=lambda c: c[:2]), bound, search, J_star)

    def _chosen(self, t: int, candidate, bound: float, search: _Search,
                J_star: float) -> IntervalChoice:
        """The accepted :class:`IntervalChoice` of a candidate ``(τ, −cost, k, plan, trigger)``."""
        _, _, k, result, trigger = candidate
        inputs = np.asarray(result.inputs, dtype=float)[:self.form.horizon - t]
        return IntervalChoice(True, inputs, trigger, k, float(result.cost), bound, search.solves,
                              search.solve_time, search.judge_time, J_star)
