"""The loop joining a controller and a plant: ``simulate(controller, plant, seed=…)``.

The controller decides (:meth:`~stmpc.control.closed_loop.SelfTriggeredController.start`,
:meth:`~stmpc.control.closed_loop.SelfTriggeredController.measure`), the plant applies
(:class:`~stmpc.control.plant.Plant`); this module only feeds one to the other and records the
run. Each call works on its own fork of the controller, so simulations can be interleaved (in
threads or generators) with the same results as run one after the other.
"""

from __future__ import annotations

import time
from collections.abc import Iterable

import numpy as np

from stmpc.control.plant import Plant
from stmpc.control.results import RunResult
from stmpc.semantics.robustness import task_robustness


def simulate(controller, plant: Plant, *, seed: int = 0, x0: np.ndarray | None = None,
             drop_measurements: Iterable[int] = ()) -> RunResult:
    """One closed-loop run over ``0..T``: ``plant`` started at ``x0`` (default the problem's)
    with ``numpy.random.default_rng(seed)``, measured at every instant the controller asks for.

    ``drop_measurements``: instants whose measurement is lost (the controller is told ``None``
    and applies its last plan one more step). Returns the :class:`RunResult` with the realised
    states, the applied inputs, the plant's (effective) disturbances, the cost ``J`` of the
    run (:mod:`stmpc.problem.cost`: the inputs, and any state terms on the realised states
    ``x_1 … x_T``) and the robustness of the whole task recomputed from the states.
    """
    began = time.perf_counter()
    ctl = controller.fork()
    scenario = ctl.scenario
    T, n, m = ctl.form.horizon, scenario.system.n, scenario.system.m
    rng = np.random.default_rng(seed)
    if hasattr(plant, "bind"):  # a plant that plays against the controller (adversarial)
        plant.bind(ctl)
    x = plant.reset(np.asarray(scenario.x0 if x0 is None else x0, dtype=float), rng)
    drops = set(drop_measurements) - {0}
    states, inputs = [x], []
    decision = ctl.start(x)
    while True:
        for u in decision.inputs:
            t = len(inputs)
            inputs.append(np.asarray(u, dtype=float).reshape(m))
            x = plant.step(t, x, inputs[-1])
            states.append(x)
        if decision.next_t >= T:
            break
        t = decision.next_t
        lost = t in drops and ctl.can_continue(t)
        decision = ctl.measure(t, None if lost else x)
    states_arr = np.array(states)
    inputs_arr = np.array(inputs).reshape(T, m)
    disturbances = _disturbances(plant, T, n)
    trace = ctl.history()
    rho = task_robustness(scenario.task, states_arr)
    return RunResult(
        seed=seed, mode=ctl.mode, states=states_arr, inputs=inputs_arr,
        disturbances=disturbances, trigger_times=tuple(trace.triggers),
        cost=scenario.cost.evaluate(inputs_arr, states_arr), robustness=float(rho),
        events=tuple(trace.events), plan_times=tuple(trace.plan_times),
        trigger_compute=tuple(trace.trigger_compute), stop_reasons=tuple(trace.reasons),
        remaining_sets=tuple(trace.remaining), wall_time=time.perf_counter() - began,
    )


def _disturbances(plant: Plant, T: int, n: int) -> np.ndarray:
    """The plant's disturbance of each step, zeros where it reports none."""
    read = getattr(plant, "disturbance", None)
    out = np.zeros((T, n))
    if read is None:
        return out
    for t in range(T):
        w = np.asarray(read(t), dtype=float).reshape(-1)
        if w.shape == (n,):
            out[t] = w
    return out
