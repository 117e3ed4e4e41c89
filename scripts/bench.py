"""Benchmarks of stmpc, one function per section (speed is measured here, never in tests).

Sections (``--section``):

* ``planner`` — Problem 1 on the drone (DESIGN.md §4) at ``t = 0`` for each K in ``--K``:
  ``--repeats`` solves with the branch and bound (``bnb``) and ``--scip-repeats`` with SCIP,
  each timed as the planner reports it (``PlanResult.solve_time``: build + solve). Prints the
  median, the interquartile range and min/max per solver and K, the ratio of the medians, the
  optimal costs, and the machine's core count. The first ``bnb`` call of a fresh planner (which
  also builds the cached rows of ``(t, I)``) is reported on its own as ``cold``.
  Then two generated families, each instance solved at ``t = 0`` with ``K = 0.15`` by bnb
  (median of ``--repeats`` solves, at most ``--budget`` seconds each instance), SCIP (one
  solve, ``--scip-time-limit``) and Gurobi on the MIQP SCIP writes (when ``gurobipy`` is
  importable; ``Threads = 1``), with the ratios of the medians and the costs:

  - *sub-tasks*: the 4-state planar double integrator of ``scenarios/planar.toml``, T = 24,
    ``N`` targets ``F[2i, 2i+12]`` (unit boxes on a circle of radius 4) plus one ``G``
    arena, ``N`` in ``--subtasks`` (default 1…8);
  - *horizon*: the drone of ``scenarios/drone.toml`` with every time bound and ``T`` scaled
    by ``T/20``, ``T`` in ``--horizons`` (default 20 40 80 160);
  - *L1*: both families' small members (``--l1-subtasks``, ``--l1-horizons``) with the cost
    ``Σ|u_k|``: the LP branch and bound against SCIP's MILP;
  - *warm*: every Problem 1 met along ``--loop-runs`` disturbed runs that re-plan every
    ``--every`` steps (drone, planar N = 4 and 6), solved cold and warm-started from the
    previous plan (``plan(..., warm_start=...)``), best of 3 each.

  ``--quick`` keeps ``N ≤ 4``, ``T ≤ 40`` (L1: ``N ≤ 2``, ``T = 20``; warm: no N = 6) and 3
  repeats. The family tables also print ``cpu med``, the median process CPU time of a whole
  ``plan`` call (robustness evaluation included; less disturbed than the wall clock by other
  processes on a shared machine). ``--baseline REV`` times the bnb of the git revision ``REV``
  (its ``python/`` tree exported, in a child process) on the same family instances first and
  adds its wall and CPU medians, nodes and the ratio ``base/new`` of the CPU medians (``!cost``
  flags a different optimum).

* ``closed_loop`` — the self-triggered loop on each scenario of ``--scenarios`` (default the
  drone and the planar double integrator) with the set backend ``--backend``: the cold
  computation of the robust feasible sets (median of ``--set-repeats``), one-step belief
  prediction, the trigger-time procedure and Problem 1 as timed inside ``--runs`` closed-loop
  runs (every trigger of every run), and the whole run (feasible sets cached). Prints medians,
  IQRs and counts per scenario, the issue's targets, and the ratio of each figure to the
  first scenario's.

* ``scaling`` — how the feasible sets, the trigger-time procedure and whole runs grow with the
  problem, on families generated here (no scenario file): ``decoupled`` (n/2 stacked double
  integrators, n = 2…12, one ``F`` and one ``G``, T = 15), ``coupled`` (a chain of n/2 masses
  joined by springs and dampers, one force per mass, ZOH, n = 4…12), ``subtasks`` (the 4-state
  planar double integrator, T = 24, N = 1…8 targets in windows plus one ``G``) and ``horizon``
  (the 4-state planar, T = 20…160). Each instance runs in a child process stopped after
  ``--instance-timeout`` s (reported as killed), the feasible sets cold once, then ``--runs``
  closed-loop runs. Per family: medians, the ratio to the smallest instance and a fitted growth
  rate (a factor per unit of the parameter from a least-squares fit of ``log t``; for the
  horizon the exponent of ``t ∝ T^p``). ``--max-n``, ``--max-N``, ``--max-T`` and
  ``--families`` limit the work. ``--route exact`` forces the exact pre-images (the row knob
  still applies) where the default takes the inner pre-image route of coupled dynamics
  (``stmpc.geometry.inner_preimage``), to compare τ̄ and samples per run.

Example::

    python scripts/bench.py --section closed_loop
    python scripts/bench.py --section closed_loop --backend julia
    python scripts/bench.py --section planner
    python scripts/bench.py --section scaling --max-n 6 --max-N 4 --max-T 40 --runs 3
    python scripts/bench.py --section planner --repeats 200 --scip-repeats 3 --K 0.05 0.3
    python scripts/bench.py --section planner --subtasks 6 8 --horizons 160 --baseline main
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DRONE = ROOT / "scenarios" / "drone.toml"


def _stats(times_s: list[float]) -> dict[str, float]:
    """Median, IQR, min and max of a list of seconds, in milliseconds."""
    ms = np.asarray(times_s) * 1e3
    q1, med, q3 = np.percentile(ms, [25, 50, 75])
    return {"median": med, "iqr": q3 - q1, "min": ms.min(), "max": ms.max()}


def bench_planner(args: argparse.Namespace) -> int:
    """Problem 1 at t = 0 on the drone: bnb vs SCIP (see the module docstring)."""
    from stmpc.io.scenario_file import load_scenario
    from stmpc.planning import Planner, PlannerSettings

    scenario = load_scenario(args.scenario)
    indices = scenario.normal_form.all_indices
    x0 = scenario.x0
    rows = []
    for K in args.K:
        cold = Planner(scenario).plan(0, x0, indices, K, settings=PlannerSettings(solver="bnb"))
        planner = Planner(scenario)
        results = {}
        for solver, repeats in (("bnb", args.repeats), ("scip", args.scip_repeats)):
            if repeats <= 0:
                continue
            settings = PlannerSettings(solver=solver)
            runs = [planner.plan(0, x0, indices, K, settings=settings) for _ in range(repeats)]
            bad = [r.status for r in runs if r.status != "optimal"]
            if bad:
                print(f"K = {K}: {solver} returned {sorted(set(bad))}", file=sys.stderr)
                return 1
            results[solver] = (runs[-1], _stats([r.solve_time for r in runs]), repeats)
        rows.append((K, cold, results))
    print(f"Problem 1, drone at t = 0 ({args.scenario.name}); machine: {os.cpu_count()} cores")
    print("times in ms (PlanResult.solve_time: build + solve)\n")
    header = (f"{'K':>6} {'solver':>6} {'n':>4} {'median':>9} {'IQR':>8} {'min':>8} {'max':>8} "
              f"{'nodes':>6} {'cost':>10}")
    print(header)
    print("-" * len(header))
    for K, cold, results in rows:
        for solver, (last, st, n) in results.items():
            print(f"{K:>6g} {solver:>6} {n:>4d} {st['median']:>9.3f} {st['iqr']:>8.3f} "
                  f"{st['min']:>8.3f} {st['max']:>8.3f} {last.nodes:>6d} {last.cost:>10.6f}")
        print(f"{K:>6g} {'cold':>6} {1:>4d} {cold.solve_time * 1e3:>9.3f} {'':>8} {'':>8} "
              f"{'':>8} {cold.nodes:>6d} {cold.cost:>10.6f}")
        if "bnb" in results and "scip" in results:
            ratio = results["scip"][1]["median"] / results["bnb"][1]["median"]
            print(f"{K:>6g} {'ratio':>6}      scip/bnb median = {ratio:.0f}x")
    if args.families:
        bench_families(args)
        bench_warm(args)
    return 0


PLANAR = ROOT / "scenarios" / "planar.toml"
FAMILY_K = 0.15


def planar_subtasks(N: int, T: int = 24, cost: str = "quadratic"):
    """The sub-task family: planar double integrator, ``N`` targets in windows, one ``G``."""
    import math
    import tomllib

    from stmpc.io.scenario_file import scenario_from_dict

    data = tomllib.loads(PLANAR.read_text())
    parts = []
    for i in range(N):
        angle = -math.pi / 2 + 2 * math.pi * i / 8
        cx, cy = 5 + 4 * math.cos(angle), 5 + 4 * math.sin(angle)
        parts.append(f"F[{2 * i},{min(T, 2 * i + 12)}] (px in [{cx - 0.5:.3f},{cx + 0.5:.3f}]"
                     f" & py in [{cy - 0.5:.3f},{cy + 0.5:.3f}])")
    parts.append(f"G[0,{T}] (px in [-1,11] & py in [-1,11])")
    data["name"] = f"planar-N{N}"
    data["system"]["x0"] = [5.0, 5.0, 0.0, 0.0]
    data["task"] = {"horizon": T, "spec": " & ".join(parts), "cost": cost}
    return scenario_from_dict(data)


def drone_horizon(T: int, cost: str = "quadratic"):
    """The horizon family: the drone with every time bound and the horizon scaled by T/20."""
    import re
    import tomllib

    from stmpc.io.scenario_file import scenario_from_dict

    data = tomllib.loads(DRONE.read_text())
    scale = T / data["task"]["horizon"]
    data["name"] = f"drone-T{T}"
    data["task"]["spec"] = re.sub(
        r"(F|G|U'|U)\[(\d+),(\d+)\]",
        lambda mt: f"{mt[1]}[{round(int(mt[2]) * scale)},{round(int(mt[3]) * scale)}]",
        data["task"]["spec"])
    data["task"]["horizon"] = T
    data["task"]["cost"] = cost
    return scenario_from_dict(data)


def _timed_plans(scenario, settings, repeats: int, budget: float, cpu: list | None = None,
                 **kw):
    """Solve Problem 1 at t = 0 up to ``repeats`` times (stop after ``budget`` s); the last
    result and the solve times. The first call (building the cached rows) is not timed.
    ``cpu``, when given, receives the process CPU seconds of each timed call (less sensitive
    than the wall clock to other processes on a shared machine)."""
    import time

    from stmpc.planning import Planner

    planner = Planner(scenario)
    indices = scenario.normal_form.all_indices
    first = planner.plan(0, scenario.x0, indices, FAMILY_K, settings=settings, **kw)
    times, last, start = [], first, time.perf_counter()
    for _ in range(repeats):
        c0 = time.process_time()
        last = planner.plan(0, scenario.x0, indices, FAMILY_K, settings=settings, **kw)
        if cpu is not None:
            cpu.append(time.process_time() - c0)
        times.append(last.solve_time)
        if time.perf_counter() - start > budget:
            break
    if not times:
        times = [first.solve_time]
    return last, times


def _gurobi_time(scenario, time_limit: float) -> tuple[float, float] | None:
    """``(seconds, objective)`` of Gurobi on the model SCIP writes, or None without gurobipy."""
    try:
        import gurobipy
    except ImportError:
        return None
    import tempfile
    import time

    from stmpc.planning import Planner
    from stmpc.planning.instance import instantiate
    from stmpc.planning.scip_adapter import write_model

    planner = Planner(scenario)
    inst = instantiate(planner.rows(0, scenario.normal_form.all_indices), scenario.x0, FAMILY_K)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "problem1.mps"
        write_model(inst, scenario.cost, path)
        model = gurobipy.read(str(path))
        model.Params.Threads = 1
        model.Params.OutputFlag = 0
        model.Params.TimeLimit = time_limit
        model.Params.MIPGap = 1e-6
        start = time.perf_counter()
        model.optimize()
        return time.perf_counter() - start, float(model.ObjVal)


def _family_rows(name: str, sizes, make, args: argparse.Namespace, cost: str = "quadratic"
                 ) -> list[tuple]:
    """One row per instance of a family: (size, bnb, bnb stats, n, scip, gurobi, cpu stats,
    baseline or None)."""
    from stmpc.planning import PlannerSettings

    rows = []
    base = _baseline_rows(args, name, sizes, cost) if args.baseline else {}
    for size in sizes:
        scenario = make(size, cost=cost)
        cpu: list[float] = []
        bnb, times = _timed_plans(scenario, PlannerSettings(solver="bnb"), args.repeats,
                                  args.budget, cpu=cpu)
        scip = None
        if args.scip_time_limit > 0:
            scip_res, scip_times = _timed_plans(
                scenario, PlannerSettings(solver="scip", time_limit=args.scip_time_limit,
                                          gap=1e-6), 1, 0.0)
            scip = (scip_times[0], scip_res.cost, scip_res.status)
        gurobi = _gurobi_time(scenario, args.scip_time_limit or 60.0)
        rows.append((size, bnb, _stats(times), len(times), scip, gurobi,
                     _stats(cpu or times), base.get(size)))
        print(f"  {name} {size}: bnb {np.median(times) * 1e3:.2f} ms", file=sys.stderr)
    return rows


FAMILY_MAKERS = {"N": "planar_subtasks", "T": "drone_horizon"}


def _baseline_rows(args: argparse.Namespace, name: str, sizes, cost: str) -> dict:
    """``{size: (wall ms, cpu ms, nodes, cost)}`` of the bnb of the git revision
    ``args.baseline`` on the same instances (``--baseline``): its ``python/`` tree is exported
    to a temporary folder and this script runs there in a child process, before the current
    tree's solves of the same family (medians of the same repeats and budget)."""
    import json
    import subprocess
    import tempfile

    kind = name.split()[-1]
    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline, "python"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
        env = {**os.environ, "PYTHONPATH": str(Path(folder) / "python")}
        spec = f"{kind}:{cost}:{','.join(str(v) for v in sizes)}"
        out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--baseline-child",
                              spec, "--repeats", str(args.repeats), "--budget",
                              str(args.budget)], env=env, check=True, capture_output=True,
                             text=True).stdout
    return {int(k): tuple(v) for k, v in json.loads(out.strip().splitlines()[-1]).items()}


def _baseline_child(spec: str, args: argparse.Namespace) -> dict:
    """The child process of :func:`_baseline_rows`: the family ``kind:cost:sizes`` timed with
    whatever ``stmpc`` is importable (the exported revision)."""
    from stmpc.planning import PlannerSettings

    kind, cost, sizes = spec.split(":")
    make = globals()[FAMILY_MAKERS[kind]]
    out = {}
    for size in (int(v) for v in sizes.split(",") if v):
        cpu: list[float] = []
        res, times = _timed_plans(make(size, cost=cost), PlannerSettings(solver="bnb"),
                                  args.repeats, args.budget, cpu=cpu)
        out[size] = (float(np.median(times)) * 1e3, float(np.median(cpu or times)) * 1e3,
                     int(res.nodes), float(res.cost))
    return out


def _print_family(title: str, label: str, rows: list[tuple]) -> None:
    print(f"\n{title}")
    header = (f"{label:>4} {'n':>4} {'bnb med':>10} {'IQR':>9} {'nodes':>7} {'bnb cost':>12} "
              f"{'scip':>10} {'scip/bnb':>9} {'scip cost':>12} {'gurobi':>10} {'gur/bnb':>8} "
              f"{'cpu med':>9}")
    if any(row[7] is not None for row in rows):
        header += f" {'base med':>9} {'base cpu':>9} {'b nodes':>7} {'base/new':>8}"
    print(header)
    print("-" * len(header))
    for size, bnb, st, n, scip, gurobi, cpu, base in rows:
        med = st["median"]
        line = (f"{size:>4} {n:>4d} {med:>10.3f} {st['iqr']:>9.3f} {bnb.nodes:>7d} "
                f"{bnb.cost:>12.6f}")
        if scip is None:
            line += f" {'-':>10} {'-':>9} {'-':>12}"
        else:
            flag = "" if scip[2] == "optimal" else "*"
            line += (f" {scip[0] * 1e3:>9.1f}{flag or ' '} {scip[0] * 1e3 / med:>8.1f}x "
                     f"{scip[1]:>12.6f}")
        if gurobi is None:
            line += f" {'n/a':>10} {'-':>8}"
        else:
            line += f" {gurobi[0] * 1e3:>10.1f} {gurobi[0] * 1e3 / med:>7.2f}x"
        line += f" {cpu['median']:>9.3f}"
        if base is not None:
            same = "" if abs(base[3] - bnb.cost) <= 1e-6 * max(1.0, abs(bnb.cost)) else " !cost"
            line += (f" {base[0]:>9.3f} {base[1]:>9.3f} {base[2]:>7d} "
                     f"{base[1] / cpu['median']:>7.2f}x{same}")
        print(line)


def bench_families(args: argparse.Namespace) -> None:
    """The sub-task and horizon families (see the module docstring)."""
    subtasks = [n for n in args.subtasks if not args.quick or n <= 4]
    horizons = [T for T in args.horizons if not args.quick or T <= 40]
    print("\ntimes in ms (PlanResult.solve_time, rows cached); * = SCIP stopped at its time "
          f"limit ({args.scip_time_limit:g} s, gap 1e-6); gurobi n/a: gurobipy not importable")
    if subtasks:
        _print_family(f"sub-task family (planar, T = 24, N targets + one G, K = {FAMILY_K})",
                      "N", _family_rows("N", subtasks, planar_subtasks, args))
    if horizons:
        _print_family(f"horizon family (drone, bounds and T scaled, K = {FAMILY_K})", "T",
                      _family_rows("T", horizons, drone_horizon, args))
    l1_sub = [n for n in args.l1_subtasks if not args.quick or n <= 2]
    l1_hor = [T for T in args.l1_horizons if not args.quick or T <= 20]
    if l1_sub:
        _print_family("L1 cost, sub-task family (LP branch and bound vs SCIP's MILP)", "N",
                      _family_rows("L1 N", l1_sub, planar_subtasks, args, cost="l1"))
    if l1_hor:
        _print_family("L1 cost, horizon family (LP branch and bound vs SCIP's MILP)", "T",
                      _family_rows("L1 T", l1_hor, drone_horizon, args, cost="l1"))


def _loop_instances(scenario, runs: int, every: int, seed: int = 0) -> list[tuple]:
    """Problem 1 instances met along disturbed runs that re-plan every ``every`` steps
    (nominal inputs applied in between, uniform disturbances from ``W``'s bounding box):
    ``(t, x, I, previous plan of the run or None)``, feasible ones only."""
    from stmpc.planning import Planner, PlannerSettings
    from stmpc.planning.condensed import bounding_box

    planner = Planner(scenario)
    form, system = scenario.normal_form, scenario.system
    w_lo, w_hi = bounding_box(scenario.W)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(runs):
        x, indices, previous, t = scenario.x0.copy(), form.all_indices, None, 0
        while t < scenario.horizon:
            result = planner.plan(t, x, indices, FAMILY_K, settings=PlannerSettings(solver="bnb"))
            if not result.feasible:
                break
            out.append((t, x.copy(), indices, previous))
            previous = result
            for k in range(min(every, scenario.horizon - t)):
                indices = form.update(indices, x, t)
                x = system.step(x, result.inputs[k], rng.uniform(w_lo, w_hi))
                t += 1
    return out


def bench_warm(args: argparse.Namespace) -> None:
    """Cold against warm-started (previous plan shifted) solves of in-loop instances."""
    from stmpc.planning import Planner, PlannerSettings

    if args.loop_runs <= 0:
        print("\nwarm starts in the loop: skipped (--loop-runs 0)")
        return
    cases = [("drone", lambda: drone_horizon(20)), ("planar N=4", lambda: planar_subtasks(4))]
    if not args.quick:
        cases.append(("planar N=6", lambda: planar_subtasks(6)))
    print(f"\nwarm starts in the loop (re-plan every {args.every} steps, "
          f"{args.loop_runs} disturbed runs, K = {FAMILY_K}); ms per solve")
    header = (f"{'case':>12} {'n':>4} {'cold med':>9} {'warm med':>9} {'warm/cold':>9} "
              f"{'cold sum':>9} {'warm sum':>9} {'nodes c/w':>11} {'same cost':>9}")
    print(header)
    print("-" * len(header))
    settings = PlannerSettings(solver="bnb")
    for name, make in cases:
        scenario = make()
        instances = _loop_instances(scenario, args.loop_runs, args.every)
        planner = Planner(scenario)
        cold, warm, nodes_c, nodes_w, same = [], [], 0, 0, True
        for t, x, indices, previous in instances:
            planner.plan(t, x, indices, FAMILY_K, settings=settings)  # rows cached
            a = [planner.plan(t, x, indices, FAMILY_K, settings=settings) for _ in range(3)]
            b = [planner.plan(t, x, indices, FAMILY_K, settings=settings, warm_start=previous)
                 for _ in range(3)]
            cold.append(min(r.solve_time for r in a))
            warm.append(min(r.solve_time for r in b))
            nodes_c += a[0].nodes
            nodes_w += b[0].nodes
            same &= abs(a[0].cost - b[0].cost) <= 1e-9 * max(1.0, abs(a[0].cost))
        c, w = np.median(cold) * 1e3, np.median(warm) * 1e3
        print(f"{name:>12} {len(cold):>4d} {c:>9.3f} {w:>9.3f} {w / c:>9.2f} "
              f"{sum(cold) * 1e3:>9.1f} {sum(warm) * 1e3:>9.1f} {nodes_c:>5d}/{nodes_w:<5d} "
              f"{str(same):>9}")


def _closed_loop_figures(path: Path, args: argparse.Namespace) -> dict[str, dict[str, float]]:
    """Timings (s lists turned into ms statistics) of one scenario; see the module docstring."""
    import time

    from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
    from stmpc.io.scenario_file import load_scenario
    from stmpc.reach.belief import Piece, predict
    from stmpc.reach.feasible_sets import compute_feasible_sets

    scenario = load_scenario(path)
    cold = []
    for _ in range(args.set_repeats):
        start = time.perf_counter()
        sets = compute_feasible_sets(scenario)
        cold.append(time.perf_counter() - start)
    controller = SelfTriggeredController(scenario, feasible_sets=sets, backend=args.backend)
    controller.run(RunOptions("uniform", 10_000))  # warm caches (planner rows, imports)
    runs = [controller.run(RunOptions("uniform", seed)) for seed in range(args.runs)]
    trigger = [s for r in runs for s in r.trigger_compute]
    plans = [s for r in runs for s in r.plan_times]
    whole = [r.wall_time for r in runs]
    # One-step prediction along the first run's first plan.
    context, system = controller.context, scenario.system
    from stmpc.planning import plan

    first = plan(scenario, 0, scenario.x0, scenario.normal_form.all_indices,
                 scenario.controller.K)
    steps = []
    for _ in range(20):
        belief = (Piece.observed(scenario.x0, scenario.normal_form.all_indices),)
        for k in range(min(scenario.controller.T_max, scenario.horizon)):
            start = time.perf_counter()
            belief = predict(belief, k, first.inputs[k], context.backend, context.geometry,
                             scenario.W, system.B, system.A)
            steps.append(time.perf_counter() - start)
    return {
        "feasible sets (cold)": {**_stats(cold), "n": len(cold), "target": 10_000.0,
                                 "extra": f"{sets.n_polytopes} polytopes"},
        "belief prediction (1 step)": {**_stats(steps), "n": len(steps), "target": np.nan,
                                       "extra": ""},
        "trigger-time procedure": {**_stats(trigger), "n": len(trigger), "target": 5.0,
                                   "extra": f"{np.mean([r.mean_interval for r in runs]):.2f} "
                                            "mean interval"},
        "Problem 1 in closed loop": {**_stats(plans), "n": len(plans), "target": 3.0,
                                     "extra": f"{np.mean([r.samples for r in runs]):.2f} "
                                              "solves/run"},
        "whole run (sets cached)": {**_stats(whole), "n": len(whole), "target": 200.0,
                                    "extra": f"T = {scenario.horizon}"},
    }


def bench_closed_loop(args: argparse.Namespace) -> int:
    """Feasible sets, prediction, trigger procedure, Problem 1 and whole runs per scenario."""
    figures = {path.stem: _closed_loop_figures(path, args) for path in args.scenarios}
    names = list(figures)
    print(f"Closed loop, backend {args.backend}; machine: {os.cpu_count()} cores; "
          f"{args.runs} runs per scenario (uniform disturbances, scenario K and T_max)")
    print("times in ms; target: the drone's figure in the issue (4-state: within 5x of the "
          "drone's)\n")
    header = (f"{'scenario':>10} {'figure':>28} {'n':>5} {'median':>9} {'IQR':>8} {'max':>9} "
              f"{'target':>7} {'/' + names[0]:>9}  note")
    print(header)
    print("-" * len(header))
    for name in names:
        for figure, st in figures[name].items():
            ratio = st["median"] / figures[names[0]][figure]["median"]
            target = "" if not np.isfinite(st["target"]) else f"{st['target']:g}"
            print(f"{name:>10} {figure:>28} {st['n']:>5d} {st['median']:>9.3f} "
                  f"{st['iqr']:>8.3f} {st['max']:>9.3f} {target:>7} {ratio:>8.2f}x  "
                  f"{st['extra']}")
    return 0


# ------------------------------------------------------------------------------------ scaling
#: Families of the scaling section and their parameter values (the parameter's name first).
FAMILIES: dict[str, tuple[str, tuple[int, ...]]] = {
    "decoupled": ("n", (2, 4, 6, 8, 10, 12)),
    "coupled": ("n", (4, 6, 8, 10, 12)),
    "subtasks": ("N", (1, 2, 3, 4, 5, 6, 7, 8)),
    "horizon": ("T", (20, 40, 80, 160)),
}


def _box_text(names: list[str], lo: float, hi: float) -> str:
    return " & ".join(f"{name} in [{lo:g},{hi:g}]" for name in names)


def _chain_dict(n: int, coupled: bool, horizon: int = 15) -> dict:
    """n/2 double integrators (decoupled) or a chain of n/2 masses joined by springs and
    dampers (one force per mass, ZOH with dt = 0.5): one F and one G on the positions."""
    d = n // 2
    dt = 0.5
    if coupled:
        from stmpc.problem.system import discretise

        k_s, c_d = 0.25, 0.1  # spring and damper between neighbours (and to the wall)
        K = np.zeros((d, d))
        for i in range(d):
            K[i, i] = 2.0 if i < d - 1 else 1.0
            if i + 1 < d:
                K[i, i + 1] = K[i + 1, i] = -1.0
        Ac = np.zeros((n, n))
        Ac[0::2, 1::2] = np.eye(d)
        Ac[1::2, 0::2] = -k_s * K
        Ac[1::2, 1::2] = -c_d * K
        Bc = np.zeros((n, d))
        Bc[1::2, :] = np.eye(d)
        A, B = discretise(Ac, Bc, dt)
    else:
        A = np.kron(np.eye(d), [[1.0, dt], [0.0, 1.0]])
        B = np.kron(np.eye(d), [[dt * dt / 2], [dt]])
    names = [f"{kind}{i + 1}" for i in range(d) for kind in ("p", "v")]
    pos = names[0::2]
    lower, upper = [], []
    for name in names:
        lower.append(-2.0 if name[0] == "p" else -3.0)
        upper.append(12.0 if name[0] == "p" else 3.0)
    lo_t, hi_t = (2.0, 4.0) if coupled else (4.0, 6.0)
    spec = (f"F[0,{horizon * 2 // 3}] ({_box_text(pos, lo_t, hi_t)}) & "
            f"G[0,{horizon}] ({_box_text(pos, -1.0, 11.0)})")
    return {
        "name": f"{'coupled' if coupled else 'decoupled'}-{n}",
        "system": {"states": names, "inputs": [f"u{i + 1}" for i in range(d)],
                   "A": np.asarray(A).tolist(), "B": np.asarray(B).tolist(),
                   "x0": [0.0] * n},
        "sets": {"X": {"lower": lower, "upper": upper},
                 "U": {"lower": [-1.5] * d, "upper": [1.5] * d},
                 "W": {"lower": [-0.02] * n, "upper": [0.02] * n}},
        "task": {"horizon": horizon, "spec": spec, "cost": "quadratic"},
        "controller": {"K": 0.05, "T_max": 5},
    }


def _target(k: int) -> tuple[float, float]:
    """Centre of the k-th target of the sub-task family: a zigzag to the right, 1.2 apart in
    x (boxes of side 2, reachable one after the other within a window of 3 steps)."""
    return 1.5 + 1.2 * k, 2.0 if k % 2 == 0 else 3.5


def _planar_dict(N: int, horizon: int) -> dict:
    """The 4-state planar double integrator with ``N`` targets in windows plus one G."""
    width = horizon // max(N, 1)
    parts = []
    for k in range(N):
        cx, cy = _target(k)
        a, b = k * width + 1, (k + 1) * width
        parts.append(f"F[{a},{b}] (px in [{cx - 1:g},{cx + 1:g}] & py in [{cy - 1:g},{cy + 1:g}])")
    parts.append(f"G[0,{horizon}] (px in [-1,11] & py in [-1,11])")
    return {
        "name": f"planar-N{N}-T{horizon}",
        "system": {"states": ["px", "py", "vx", "vy"], "inputs": ["ax", "ay"],
                   "A": [[1, 0, 0.5, 0], [0, 1, 0, 0.5], [0, 0, 1, 0], [0, 0, 0, 1]],
                   "B": [[0.125, 0], [0, 0.125], [0.5, 0], [0, 0.5]],
                   "x0": [0.0, 0.0, 0.0, 0.0]},
        "sets": {"X": {"lower": [-2, -2, -3, -3], "upper": [12, 12, 3, 3]},
                 "U": {"lower": [-1.5, -1.5], "upper": [1.5, 1.5]},
                 "W": {"lower": [-0.02] * 4, "upper": [0.02] * 4}},
        "task": {"horizon": horizon, "spec": " & ".join(parts), "cost": "quadratic"},
        "controller": {"K": 0.05, "T_max": 5},
    }


def scaling_scenario(family: str, value: int) -> dict:
    """The scenario dictionary of one instance of a scaling family."""
    if family in ("decoupled", "coupled"):
        return _chain_dict(value, family == "coupled")
    if family == "subtasks":
        return _planar_dict(value, 24)
    if family == "horizon":
        return _planar_dict(2, value)
    raise ValueError(f"unknown family {family!r}")


def scaling_instance(family: str, value: int, runs: int, route: str = "auto") -> dict:
    """Feasible sets (cold), trigger procedure and whole runs of one instance (in seconds);
    ``route``: ``"auto"`` (the library's choice) or ``"exact"`` (no inner pre-image route)."""
    import time

    from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
    from stmpc.io.scenario_file import scenario_from_dict
    from stmpc.reach.feasible_sets import compute_feasible_sets

    scenario = scenario_from_dict(scaling_scenario(family, value), f"<{family} {value}>")
    start = time.perf_counter()
    sets = compute_feasible_sets(scenario, inner_route=False if route == "exact" else None)
    out = {"sets": time.perf_counter() - start, "polytopes": sets.n_polytopes,
           "reduced": sets.stats.get("reduced", 0.0), "inner": sets.stats.get("inner_route", 0.0)}
    if runs <= 0:
        return out
    import json

    print(json.dumps(out), flush=True)  # the sets' figures survive a timeout of the runs
    controller = SelfTriggeredController(scenario, feasible_sets=sets)
    results = [controller.run(RunOptions("uniform", seed)) for seed in range(runs)]
    trigger = [s for r in results for s in r.trigger_compute]
    out.update(trigger=float(np.median(trigger)) if trigger else float("nan"),
               run=float(np.median([r.wall_time for r in results])),
               tau=float(np.mean([r.mean_interval for r in results])),
               samples=float(np.mean([r.samples for r in results])),
               sat=float(np.mean([r.satisfied for r in results])))
    return out


def _run_child(family: str, value: int, runs: int, timeout: float, route: str = "auto"
               ) -> dict:
    """:func:`scaling_instance` in a child process; ``{"error": ...}`` when it fails or is
    stopped after ``timeout`` s."""
    import json
    import subprocess

    cmd = [sys.executable, str(Path(__file__).resolve()), "--scaling-instance",
           f"{family}:{value}", "--runs", str(runs), "--route", route]
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "python") + os.pathsep + env.get("PYTHONPATH", "")
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired as exc:
        partial = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        lines = [line for line in partial.splitlines() if line.startswith("{")]
        if lines:  # the sets were done; the closed-loop runs were not
            return {**json.loads(lines[-1]), "note": f"runs killed after {timeout:g} s"}
        return {"error": f"killed after {timeout:g} s"}
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["?"])[-1]
        return {"error": last[:60]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def _growth(xs: list[float], ys: list[float], power: bool) -> str:
    """Least-squares growth of ``ys``: factor per unit of ``x`` (or the exponent of ``x``)."""
    pts = [(x, y) for x, y in zip(xs, ys, strict=True) if np.isfinite(y) and y > 0]
    if len(pts) < 2:
        return "-"
    x = np.array([p[0] for p in pts], float)
    y = np.log([p[1] for p in pts])
    slope = np.polyfit(np.log(x) if power else x, y, 1)[0]
    return f"T^{slope:.2f}" if power else f"{np.exp(slope):.2f}^x"


def bench_scaling(args: argparse.Namespace) -> int:
    """Growth of the set computations with n, N and T (see the module docstring)."""
    limits = {"n": args.max_n, "N": args.max_N, "T": args.max_T}
    print(f"Scaling; machine: {os.cpu_count()} cores; {args.runs} closed-loop runs per "
          f"instance; instances stopped after {args.instance_timeout:g} s")
    print("sets: feasible sets cold (s); tau: mean interval; smp: samples per run; "
          "trigger: trigger-time procedure, median over every "
          "trigger (ms); run: whole run, median (ms)\n")
    for family in args.families:
        param, values = FAMILIES[family]
        values = [v for v in values if v <= limits[param]]
        rows = [(v, _run_child(family, v, args.runs, args.instance_timeout, args.route))
                for v in values]
        print(f"family {family} ({param})")
        header = (f"{param:>4} {'sets s':>9} {'/first':>7} {'polys':>6} {'trigger ms':>11} "
                  f"{'/first':>7} {'run ms':>9} {'/first':>7} {'tau':>5} {'smp':>5} {'sat':>5}")
        print(header)
        print("-" * len(header))
        first: dict[str, float] = {}
        for v, r in rows:
            if "error" in r:
                print(f"{v:>4} {r['error']}")
                continue
            cells = []
            for key, scale, width in (("sets", 1.0, 9), ("trigger", 1e3, 11), ("run", 1e3, 9)):
                value = r.get(key, float("nan")) * scale
                first.setdefault(key, value)
                cells.append(f"{value:>{width}.3f} {value / first[key]:>6.2f}x")
            note = r.get("note", "")
            if r.get("reduced"):
                note = f"{int(r['reduced'])} pre-images reduced (inner) {note}"
            if r.get("inner"):
                note = f"inner pre-images {note}"
            print(f"{v:>4} {cells[0]} {r['polytopes']:>6d} {cells[1]} {cells[2]} "
                  f"{r.get('tau', float('nan')):>5.2f} {r.get('samples', float('nan')):>5.1f} "
                  f"{r.get('sat', float('nan')):>5.2f}  {note}")
        ok = [(v, r) for v, r in rows if "error" not in r]
        xs = [float(v) for v, _ in ok]
        growth = [f"{key} {_growth(xs, [r.get(key, np.nan) for _, r in ok], param == 'T')}"
                  for key in ("sets", "trigger", "run")]
        print(f"growth ({param}): " + ", ".join(growth) + "\n")
    return 0


#: Section name -> (function, one-line description).
SECTIONS: dict[str, tuple[Callable[[argparse.Namespace], int], str]] = {
    "planner": (bench_planner, "Problem 1 on the drone at t = 0, bnb vs SCIP"),
    "closed_loop": (bench_closed_loop, "feasible sets, prediction, trigger time, Problem 1 "
                                       "and whole runs per scenario"),
    "scaling": (bench_scaling, "growth with the state dimension, the sub-tasks and the horizon"),
}


def build_parser() -> argparse.ArgumentParser:
    """The command line of the benchmarks."""
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="\n".join(f"  {name}: {desc}" for name, (_, desc) in SECTIONS.items()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--section", choices=sorted(SECTIONS), action="append",
                        help="section to run (repeatable; default: all)")
    parser.add_argument("--scenario", type=Path, default=DRONE,
                        help="scenario file (default: scenarios/drone.toml)")
    parser.add_argument("--K", type=float, nargs="+", default=[0.001, 0.05, 0.15, 0.3],
                        help="robustness thresholds (planner section)")
    parser.add_argument("--repeats", type=int, default=50, help="bnb solves per K")
    parser.add_argument("--scip-repeats", type=int, default=5, help="SCIP solves per K")
    parser.add_argument("--subtasks", type=int, nargs="*", default=list(range(1, 9)),
                        help="sub-task family sizes N (planner section)")
    parser.add_argument("--horizons", type=int, nargs="*", default=[20, 40, 80, 160],
                        help="horizon family sizes T (planner section)")
    parser.add_argument("--budget", type=float, default=5.0,
                        help="seconds of bnb repeats per family instance (planner section)")
    parser.add_argument("--scip-time-limit", type=float, default=30.0,
                        help="SCIP time limit per family instance, 0 skips SCIP (planner)")
    parser.add_argument("--no-families", dest="families", action="store_false",
                        help="only the drone table (planner section)")
    parser.add_argument("--l1-subtasks", type=int, nargs="*", default=[1, 2, 3, 4],
                        help="sub-task family sizes with the L1 cost (planner section)")
    parser.add_argument("--l1-horizons", type=int, nargs="*", default=[20, 40, 80],
                        help="horizon family sizes with the L1 cost (planner section)")
    parser.add_argument("--every", type=int, default=2,
                        help="steps between re-plans in the warm-start runs (planner)")
    parser.add_argument("--loop-runs", type=int, default=3,
                        help="disturbed runs per case for the warm-start figure (planner)")
    parser.add_argument("--baseline", metavar="REV",
                        help="also time the bnb of git revision REV on the family instances "
                             "(planner section; ratio base/new of the CPU medians)")
    parser.add_argument("--baseline-child", help=argparse.SUPPRESS)
    parser.add_argument("--quick", action="store_true",
                        help="small family members only (N <= 4, T <= 40), 3 repeats")
    parser.add_argument("--scenarios", type=Path, nargs="+",
                        default=[DRONE, ROOT / "scenarios" / "planar.toml"],
                        help="scenario files (closed_loop section; ratios to the first)")
    parser.add_argument("--backend", choices=("python", "julia"), default="python",
                        help="set backend (closed_loop section)")
    parser.add_argument("--runs", type=int, default=20, help="closed-loop runs per scenario")
    parser.add_argument("--set-repeats", type=int, default=3,
                        help="cold feasible-set computations per scenario")
    parser.add_argument("--families", nargs="+", choices=sorted(FAMILIES),
                        default=list(FAMILIES), help="families (scaling section)")
    parser.add_argument("--max-n", type=int, default=12, help="largest state dimension")
    parser.add_argument("--max-N", type=int, default=8, help="most sub-tasks")
    parser.add_argument("--max-T", type=int, default=160, help="longest horizon")
    parser.add_argument("--instance-timeout", type=float, default=300.0,
                        help="seconds before an instance is stopped (scaling section)")
    parser.add_argument("--route", choices=("auto", "exact"), default="auto",
                        help="pre-image route of the feasible sets (scaling section)")
    parser.add_argument("--scaling-instance", help=argparse.SUPPRESS)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the chosen sections in order; the exit code is the first non-zero one."""
    args = build_parser().parse_args(argv)
    if args.baseline_child:  # child process of --baseline: one JSON line
        import json

        print(json.dumps(_baseline_child(args.baseline_child, args)))
        return 0
    if args.scaling_instance:  # child process of the scaling section: one JSON line
        import json

        family, value = args.scaling_instance.split(":")
        print(json.dumps(scaling_instance(family, int(value), args.runs, args.route)))
        return 0
    if args.quick:
        args.repeats = min(args.repeats, 3)
        args.scip_repeats = min(args.scip_repeats, 1)
    code = 0
    for name in args.section or list(SECTIONS):
        func, _ = SECTIONS[name]
        code = code or func(args)
    return code


if __name__ == "__main__":
    sys.exit(main())
