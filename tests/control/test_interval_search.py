"""The interval-aware search's shortcuts (DESIGN.md §3.10) change no decision: the screen's
bound on a plan's interval is never below the trigger procedure's, the top-down determinacy
test gives the same interval and belief, and a search with every shortcut off (no screen, no
reuse of judged plans, no skipped solve, no remembered answer) applies the same plans."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import stmpc.control.interval_plan as interval_plan
from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.control.interval_screen import IntervalScreen
from stmpc.reach.trigger import trigger_time


def _controller(scenario, K, T_max, **interval):
    settings = replace(scenario.controller, K=K, T_max=T_max, **interval)
    return SelfTriggeredController(scenario, settings)


def _plans(scenario, controller, seeds, disturbances=("uniform", "vertex")):
    """(t, x, I, inputs) at every trigger of some runs, plus random input sequences in U from
    the same states: plans the procedure calls long, short and unsafe."""
    rng = np.random.default_rng(7)
    lower, upper = -2.5, 2.5  # the drone's U
    T = scenario.normal_form.horizon
    out = []
    for disturbance in disturbances:
        for seed in seeds:
            run = controller.run(RunOptions(disturbance, seed))
            for n, t in enumerate(run.trigger_times):
                x = np.asarray(run.states[t])
                indices = frozenset(run.remaining_sets[n])
                out.append((t, x, indices, np.asarray(run.inputs[t:T])))
                out.append((t, x, indices, rng.uniform(lower, upper, size=(T - t, 1))))
    return out


@pytest.mark.parametrize("T_max", [5, 10])
def test_screen_bound_is_never_below_the_interval(drone, T_max):
    controller = _controller(drone, 0.05, T_max)
    screen = IntervalScreen(controller.context)
    proved = 0
    for t, x, indices, inputs in _plans(drone, controller, range(3)):
        steps = min(T_max, drone.normal_form.horizon - t)
        judged = trigger_time(t, x, indices, inputs, controller.context, T_max,
                              drone.normal_form.horizon)
        unsafe = screen.unsafe_step(t, x, indices, inputs, steps)
        if unsafe is None:
            continue
        proved += 1
        assert judged.tau <= max(1, unsafe - 1), (t, x, judged.tau, unsafe)
        assert judged.reason in ("unsafe", "numerical") and judged.unsafe_at <= unsafe
    assert proved >= 5, "the screen proved no plan unsafe: the test checks nothing"


def test_top_down_determinacy_gives_the_same_interval(drone):
    controller = _controller(drone, 0.05, 10)
    T = drone.normal_form.horizon
    indeterminate = 0
    for t, x, indices, inputs in _plans(drone, controller, range(2)):
        a = trigger_time(t, x, indices, inputs, controller.context, 10, T)
        b = trigger_time(t, x, indices, inputs, controller.context, 10, T, top_down=True)
        assert (a.tau, a.reason, a.unsafe_at) == (b.tau, b.reason, b.unsafe_at)
        assert len(a.belief) == len(b.belief)
        for p, q in zip(a.belief, b.belief, strict=True):
            assert p.indices == q.indices
            np.testing.assert_array_equal(p.polytope.b, q.polytope.b)
        assert set(b.indeterminate) <= set(a.indeterminate)
        assert all(k > a.tau for k in b.indeterminate)
        indeterminate += bool(a.indeterminate)
    assert indeterminate, "no plan had an indeterminate step: the test checks nothing"


def _without_shortcuts(monkeypatch):
    monkeypatch.setattr(interval_plan.IntervalScreen, "unsafe_step", lambda self, *a: None)
    monkeypatch.setattr(interval_plan.IntervalPlanner, "known", staticmethod(lambda *a: None))
    monkeypatch.setattr(interval_plan, "holds", lambda *a: False)
    monkeypatch.setattr(interval_plan, "CHOICE_MEMO_SIZE", 0)


@pytest.mark.parametrize("T_max,K,eps,basis", [(5, 0.05, 0.3, "run"), (10, 0.05, 0.3, "run"),
                                               (10, 0.05, 1.2, "plan")])
def test_shortcuts_change_no_decision(drone, monkeypatch, T_max, K, eps, basis):
    interval = dict(interval_aware=True, interval_budget=eps, interval_budget_basis=basis)
    fast = _controller(drone, K, T_max, **interval)
    runs = [fast.run(RunOptions(d, s)) for d in ("uniform", "vertex") for s in range(3)]
    assert fast.interval_planner._choices, "no answer was remembered"
    with monkeypatch.context() as patch:
        _without_shortcuts(patch)
        slow = _controller(drone, K, T_max, **interval)
        reference = [slow.run(RunOptions(d, s)) for d in ("uniform", "vertex") for s in range(3)]
        assert not slow.interval_planner._choices
    applied = 0
    for run, ref in zip(runs, reference, strict=True):
        assert run.trigger_times == ref.trigger_times
        np.testing.assert_array_equal(run.inputs, ref.inputs)
        assert [(e.t, e.kind, e.detail) for e in run.events] == \
            [(e.t, e.kind, e.detail) for e in ref.events]
        applied += sum(e.kind == "interval_plan" for e in run.events)
    assert applied, "no interval-aware plan was applied: the test checks nothing"


def test_a_repeated_trigger_takes_the_remembered_answer(drone):
    def controller():
        return _controller(drone, 0.05, 10, interval_aware=True, interval_budget=1.2,
                           interval_budget_basis="plan")

    warm = controller()
    warm.run(RunOptions("uniform", 0))
    planner = warm.interval_planner
    assert any(key[0] == 0 for key in planner._choices)  # t = 0: the same x0 in every run
    calls = []
    original = planner._search
    planner._search = lambda *a, **k: calls.append(a[0]) or original(*a, **k)
    again = warm.run(RunOptions("uniform", 1))
    assert calls and 0 not in calls, calls  # later triggers searched, t = 0 remembered
    fresh = controller().run(RunOptions("uniform", 1))
    assert again.trigger_times == fresh.trigger_times
    np.testing.assert_array_equal(again.inputs, fresh.inputs)
    assert [(e.t, e.kind, e.detail) for e in again.events] == \
        [(e.t, e.kind, e.detail) for e in fresh.events]


def test_a_screened_candidate_is_judged_only_when_it_could_win():
    from types import SimpleNamespace

    from stmpc.control.interval_plan import _SequenceCandidate, best_sequence

    judged = []

    def judge(inputs):
        judged.append(float(inputs[0]))
        return SimpleNamespace(tau=int(inputs[1]))

    def pending(name, tau, bound):
        return _SequenceCandidate(None, np.array([name, tau]), None, bound)

    def done(name, tau):
        return _SequenceCandidate(None, np.array([name, tau]), SimpleNamespace(tau=tau), tau)

    # bound 6 > τ* = 3 and ≥ the state candidate's 6: judged (interval 6), and it wins the
    # tie with the later judged one (the first with the longest interval)
    best = best_sequence([pending(1, 6, 6), done(2, 6)], 3, 6, judge)
    assert judged == [1] and best.inputs[0] == 1 and best.tau_at_most == 6
    # without a state candidate every bound above τ* is judged
    judged.clear()
    best = best_sequence([done(1, 4), pending(2, 7, 8)], 3, None, judge)
    assert judged == [2] and best.inputs[0] == 2
    # bounds at τ* or below the state candidate's interval: not judged, not chosen
    judged.clear()
    best = best_sequence([pending(1, 3, 3), pending(2, 5, 5), done(3, 4)], 3, 6, judge)
    assert judged == [] and best.inputs[0] == 3
