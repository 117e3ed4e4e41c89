"""Would the previous instant's proof prove the next one? (DESIGN.md §4.1, warm starts.)

Along disturbed runs of the planner bench's planar sub-task family that re-plan every
``--every`` steps (the instances of ``scripts/bench.py --section planner``'s warm-start table),
for each pair of consecutive solves ``t → t'`` this script takes every leaf of the branch and
bound at ``t`` that needed a QP and was pruned there (DAQP exit −1: infeasible, or stopped at
the incumbent as its objective bound), builds its dual certificate at ``t`` with tools that
return one — a Farkas ray from a HiGHS LP for an infeasible leaf, the optimal multipliers of
the leaf's QP solved without the bound otherwise — carries the multipliers to the rows of
``t'`` with the same identity (row of ``X``, or predicate, at the same absolute instant) and
evaluates the Lagrangian dual function there (the box kept as a constraint: ``H`` is diagonal
in this family). It prints how many of these leaves the carried certificate still prunes at
``t'`` against the optimum at ``t'`` (weak duality: a valid lower bound whatever the match),
and what DAQP itself returns at those exits (multipliers, last iterate)::

    python scripts/proof_transfer.py --subtasks 4 --runs 3
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import numpy as np


def _bench():
    spec = importlib.util.spec_from_file_location("bench", Path(__file__).with_name("bench.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row_keys(inst, compiled, n_x: int) -> list:
    """Identities of the instance's rows that do not depend on ``t``."""
    h, t, enc = inst.n_hard, inst.t, compiled.encoding
    keys = []
    for r in range(inst.A.shape[0]):
        if r < h:
            keys.append(("X", t + r // n_x + 1, r % n_x))
        elif r - h < enc.n_rows:
            q = r - h
            keys.append(("P", int(enc.instants[q]), enc.coeffs[q].tobytes(), float(enc.bounds[q])))
        else:
            keys.append(("first", t, r))
    return keys


def _farkas(G, w, lo, hi):
    """``y ≥ 0`` with ``Gᵀy + ν = 0``, ``yᵀw + ν⁺ᵀhi − ν⁻ᵀlo = −1`` (HiGHS), or ``None``."""
    from scipy.optimize import linprog

    d = G.shape[1]
    A_eq = np.vstack([np.hstack([G.T, np.eye(d), -np.eye(d)]), np.concatenate([w, hi, -lo])[None]])
    b_eq = np.concatenate([np.zeros(d), [-1.0]])
    cost = np.concatenate([np.ones(G.shape[0]), np.full(2 * d, 1e-3)])
    res = linprog(cost, A_eq=A_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    return res.x[:G.shape[0]] if res.status == 0 else None


def _dual_value(h, G, w, lam, lo, hi) -> float:
    """``min_{lo ≤ u ≤ hi} ½ uᵀdiag(h)u + λᵀ(Gu − w)``."""
    g = G.T @ lam
    u = np.clip(-g / h, lo, hi)
    return float(u @ (0.5 * h * u + g) - lam @ w)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--subtasks", type=int, default=4, help="targets N of the planar family")
    parser.add_argument("--runs", type=int, default=3, help="disturbed runs")
    parser.add_argument("--every", type=int, default=2, help="steps between re-plans")
    args = parser.parse_args(argv)

    import daqp

    from stmpc.planning import Planner, PlannerSettings, bnb

    bench = _bench()
    scenario = bench.planar_subtasks(args.subtasks)
    instances = bench._loop_instances(scenario, args.runs, args.every)
    planner = Planner(scenario)
    settings = PlannerSettings(solver="bnb")
    n_x = scenario.X.A.shape[0]
    log, seen = [], {}
    workspace, search = bnb._workspace, bnb._search

    class Logged:
        def __init__(self, qp):
            self.qp = qp

        solves = property(lambda self: self.qp.solves)

        def set_linear(self, f):
            self.qp.set_linear(f)

        def solve(self, row_upper, warm=None, bound=np.inf):
            sol = self.qp.solve(row_upper, warm, bound)
            log.append((np.isfinite(row_upper), sol.status))
            return sol

    def logged_workspace(inst, H):
        qp, metric = workspace(inst, H)
        return Logged(qp), metric

    def logged_search(solver, inst, *rest, **kw):
        seen["inst"] = inst
        return search(solver, inst, *rest, **kw)

    bnb._workspace, bnb._search = logged_workspace, logged_search
    counts = dict(qps=0, stopped=0, infeasible=0, inf_proved=0, bounded=0, bnd_proved=0)
    daqp_exit = None
    previous = None
    try:
        for t, x, indices, last in instances:
            log.clear()
            result = planner.plan(t, x, indices, bench.FAMILY_K, settings=settings)
            inst = seen["inst"]
            current = (inst, _row_keys(inst, planner.rows(t, indices), n_x), list(log),
                       result.cost)
            counts["qps"] += len(log)
            if last is not None and previous is not None:
                p_inst, p_keys, p_log, _ = previous
                inst, keys, _, optimum = current
                h = np.diag(planner.hessian(t))
                if np.count_nonzero(planner.hessian(t)) != np.count_nonzero(h):
                    raise SystemExit("the family's H is not diagonal")
                limit = optimum - 1e-9 * abs(optimum)
                index = {k: i for i, k in enumerate(keys)}
                beta, p_beta, d0 = inst.beta, p_inst.beta, p_inst.n_vars
                for mask, status in p_log:
                    if status == 1:
                        continue
                    counts["stopped"] += 1
                    rows = np.flatnonzero(mask)
                    G, w = p_inst.A[rows], p_beta[rows]
                    y = _farkas(G, w, p_inst.u_lower, p_inst.u_upper)
                    if y is not None:
                        counts["infeasible"] += 1
                        lam = 1e6 * y
                    else:
                        counts["bounded"] += 1
                        upper = np.concatenate([p_inst.u_upper, np.full(p_inst.A.shape[0],
                                                                        np.inf)])
                        upper[d0 + rows] = w
                        lower = np.concatenate([p_inst.u_lower, np.full(p_inst.A.shape[0],
                                                                        -np.inf)])
                        _, _, _, info = daqp.solve(planner.hessian(p_inst.t), np.zeros(d0),
                                                   p_inst.A, upper, lower)
                        lam = info["lam"][d0:][rows]
                    carried = [(index[p_keys[r]], v) for r, v in zip(rows, lam, strict=True)
                               if v > 0 and p_keys[r] in index]
                    if not carried:
                        continue
                    to = np.array([r for r, _ in carried])
                    vals = np.array([v for _, v in carried])
                    proved = _dual_value(h, inst.A[to], beta[to], vals, inst.u_lower,
                                         inst.u_upper) >= limit
                    counts["inf_proved" if y is not None else "bnd_proved"] += int(proved)
            previous = current
        # what DAQP returns at an exit -1 (one infeasible QP)
        H = np.diag([2.0, 1.0])
        A = np.array([[1.0, 0.0], [-1.0, 0.0]])
        _, _, flag, info = daqp.solve(H, np.zeros(2), A, np.array([1, 1, -1.0, -1.0]),
                                      np.array([-1, -1, -np.inf, -np.inf]))
        daqp_exit = (flag, np.array(info["lam"]))
    finally:
        bnb._workspace, bnb._search = workspace, search
    print(f"planar N = {args.subtasks}, {args.runs} runs, re-plan every {args.every} steps: "
          f"{len(instances)} solves, {counts['qps']} QPs")
    print(f"leaves at t pruned by DAQP exit -1 (pairs t -> t'): {counts['stopped']}")
    print(f"  infeasible (Farkas ray, HiGHS): {counts['infeasible']}, still proved at t': "
          f"{counts['inf_proved']}")
    print(f"  above the incumbent (optimal duals): {counts['bounded']}, still proved at t': "
          f"{counts['bnd_proved']}")
    flag, lam = daqp_exit
    print(f"DAQP on an infeasible 2-input QP (u0 <= -1, u0 >= 1): exit {flag}, multipliers "
          f"{np.array2string(lam, precision=3)} (no certificate: a Farkas ray would be "
          "[0 0 1 1])")
    return 0


if __name__ == "__main__":
    sys.exit(main())
