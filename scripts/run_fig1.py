"""Reproduce Fig. 1 of the paper: closed-loop drone trajectories (DESIGN.md §4).

(a) ``K = 0.001``, ``T_max = 5``: two trajectories chosen the way the paper describes, among
``--candidates`` seeded runs (default 50): one that reaches the last U' target (A3_2) late and
so triggers more often, one that reaches it early. "Reaches" is the witness instant of that
U' sub-task on the realised trajectory: the first ``t ∈ [a, b]`` where its target holds and its
hold region has held since ``a``. Late: the latest witness instant (ties: most samples);
early: the earliest (ties: fewest samples). (b) ``K = 0.3``, ``T_max = 5``: one trajectory
(seed ``--seed``).

Writes ``<out>/fig1a.png`` and ``<out>/fig1b.png`` (6.4 × 4 in, 150 dpi) and prints the chosen
runs and the wall time. Example::

    python scripts/run_fig1.py --candidates 50
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def last_until(form) -> int:
    """Index of the U' sub-task with the latest window start (the drone's A3 sub-task)."""
    candidates = [i for i, s in enumerate(form.subtasks) if s.kind == "U"]
    if not candidates:
        raise ValueError("the task has no U' sub-task")
    return max(candidates, key=lambda i: (form.subtasks[i].a, form.subtasks[i].b, i))


def witness_instant(form, i: int, states: np.ndarray) -> int | None:
    """First ``t ∈ [a_i, b_i]`` with ``x_t ∈ H¹ ∩ H²`` and ``x_s ∈ H¹`` for ``s ∈ [a_i, t]``
    (the U' semantics, DESIGN.md §1), or ``None`` when the sub-task is not met."""
    sub = form.subtasks[i]
    keep, goal = form.keep_region(i), form.witness_region(i)
    for t in range(sub.a, min(sub.b, states.shape[0] - 1) + 1):
        if not bool(keep.holds(states[t])):
            return None
        if bool(goal.holds(states[t])):
            return t
    return None


def target_of(scenario, i: int) -> str:
    """Name of the scenario region that is the target (φ2) of sub-task ``i``, else
    ``"the target"``."""
    from stmpc.plotting.regions import first_state_interval, same_interval
    from stmpc.spec.parser import parse_state_formula

    dim = scenario.system.n
    goal = first_state_interval(scenario.normal_form.subtasks[i].reach, dim)
    for name, text in scenario.regions.items():
        interval = first_state_interval(parse_state_formula(text, scenario.state_names), dim)
        if goal is not None and interval is not None and same_interval(goal, interval):
            return name
    return "the target"


def choose_pair(runs: Sequence[Mapping[str, Any]], form) -> tuple[Mapping, Mapping]:
    """(late, early) runs as in the module docstring; runs that never meet the target are
    considered late (witness ``T + 1``)."""
    i = last_until(form)

    def witness(run: Mapping[str, Any]) -> int:
        t = witness_instant(form, i, np.asarray(run["states"], dtype=float))
        return form.horizon + 1 if t is None else t

    ordered = sorted(runs, key=lambda r: (witness(r), len(r["trigger_times"]), r["seed"]))
    early = ordered[0]
    late = max(runs, key=lambda r: (witness(r), len(r["trigger_times"]), -r["seed"]))
    if late is early and len(ordered) > 1:
        late = ordered[-1]
    return late, early


def describe(run: Mapping[str, Any], form) -> str:
    """One line about a run: seed, samples, trigger instants, witness instant, cost."""
    t = witness_instant(form, last_until(form), np.asarray(run["states"], dtype=float))
    return (f"seed {run['seed']}: {len(run['trigger_times'])} samples at "
            f"{list(run['trigger_times'])}, target reached at t = {t}, "
            f"cost {run['cost']:.4f}, robustness {run['robustness']:.4f}")


def parser() -> argparse.ArgumentParser:
    """Command-line options (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "drone.toml")
    p.add_argument("--candidates", type=int, default=50,
                   help="seeds searched for the two Fig. 1(a) trajectories (default 50)")
    p.add_argument("--seed", type=int, default=0, help="first seed; also the Fig. 1(b) run")
    p.add_argument("--T-max", type=int, default=5, dest="T_max")
    p.add_argument("--K-a", type=float, default=0.001, dest="K_a")
    p.add_argument("--K-b", type=float, default=0.3, dest="K_b")
    p.add_argument("--robust-first-step", choices=("on", "off"), default=None,
                   help="default: the scenario's setting")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", type=Path, default=ROOT / "results", help="output folder")
    p.add_argument("--cache-dir", type=Path, default=None)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Simulate, choose, plot; returns the exit code."""
    start = time.perf_counter()
    args = parser().parse_args(argv)
    if args.candidates < 2:
        raise SystemExit("--candidates must be >= 2")
    from stmpc.experiments.grid import Cell, Sweep
    from stmpc.experiments.sweep import run_sweep
    from stmpc.io.scenario_file import load_scenario
    from stmpc.plotting import plot_trajectories
    from stmpc.plotting.trajectory import region_label

    scenario = load_scenario(args.scenario)
    robust = (scenario.controller.robust_first_step if args.robust_first_step is None
              else args.robust_first_step == "on")
    dist = scenario.simulation.disturbance
    cell_a = Cell(args.K_a, args.T_max, "self_triggered", robust, dist)
    cell_b = Cell(args.K_b, args.T_max, "self_triggered", robust, dist)
    seeds = tuple(range(args.seed, args.seed + args.candidates))
    outcome = run_sweep(scenario, Sweep((cell_a,), seeds), workers=args.workers,
                        keep_runs=True, cache_dir=args.cache_dir)
    outcome_b = run_sweep(scenario, Sweep((cell_b,), (args.seed,)), workers=1,
                          keep_runs=True, cache_dir=args.cache_dir)
    if outcome.failures or outcome_b.failures:
        for failure in outcome.failures + outcome_b.failures:
            print(f"run {failure.key} failed:\n{failure.error}", file=sys.stderr)
        return 1
    form = scenario.normal_form
    runs = [outcome.runs[r.key] | {"seed": r.seed} for r in outcome.records]
    late, early = choose_pair(runs, form)
    target_name = region_label(target_of(scenario, last_until(form)))
    mode = "robust first step " + ("on" if robust else "off")
    args.out.mkdir(parents=True, exist_ok=True)
    i = last_until(form)
    labels = [
        f"trajectory {k} (seed {run['seed']}): {target_name} at t = "
        f"{witness_instant(form, i, np.asarray(run['states'], dtype=float))}, "
        f"{len(run['trigger_times'])} samples"
        for k, run in ((1, late), (2, early))
    ]
    fig = plot_trajectories(
        scenario, [late, early], labels, ylabel="altitude z [m]",
        title=f"K = {args.K_a:g}, T_max = {args.T_max}, {mode}; dots: trigger instants")
    fig.savefig(args.out / "fig1a.png")
    run_b = outcome_b.runs[outcome_b.records[0].key] | {"seed": args.seed}
    fig = plot_trajectories(
        scenario, [run_b], [f"seed {args.seed}, {len(run_b['trigger_times'])} samples"],
        ylabel="altitude z [m]",
        title=f"K = {args.K_b:g}, T_max = {args.T_max} ({mode}); dots: trigger instants")
    fig.savefig(args.out / "fig1b.png")
    print(f"Fig. 1(a), K = {args.K_a:g}: trajectory 1 {describe(late, form)}")
    print(f"Fig. 1(a), K = {args.K_a:g}: trajectory 2 {describe(early, form)}")
    print(f"Fig. 1(b), K = {args.K_b:g}: {describe(run_b, form)}")
    print(f"wrote {args.out / 'fig1a.png'} and {args.out / 'fig1b.png'}; "
          f"wall time {time.perf_counter() - start:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
