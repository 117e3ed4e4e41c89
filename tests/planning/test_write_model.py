"""``stmpc plan --write-model`` and :func:`~stmpc.planning.scip_adapter.write_model`: the
written MIQP/MILP, read back and solved by SCIP, has Problem 1's optimum."""

from __future__ import annotations

from dataclasses import replace

import pytest

from stmpc.cli import main
from stmpc.planning import plan, planner_for
from stmpc.planning.instance import instantiate
from stmpc.planning.scip_adapter import write_model
from stmpc.problem.cost import L1InputCost

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def solve_file(path) -> float:
    from pyscipopt import Model

    model = Model()
    model.hideOutput()
    model.readProblem(str(path))
    model.setParam("limits/gap", 1e-9)
    model.optimize()
    assert model.getStatus() == "optimal"
    return float(model.getObjVal())


@pytest.mark.parametrize("suffix", [".lp", ".mps"])
def test_cli_writes_a_model_with_the_plans_optimum(tmp_path, capsys, suffix):
    path = tmp_path / f"problem1{suffix}"
    code = main(["plan", str(ROOT / "scenarios" / "drone.toml"), "--K", "0.15",
                 "--write-model", str(path), "--json"])
    out = capsys.readouterr()
    assert code == 0 and path.exists() and "model written" in out.err
    cost = __import__("json").loads(out.out)["cost"]
    assert abs(solve_file(path) - cost) <= 1e-6 * max(1.0, abs(cost))


def test_l1_model_and_bad_names(drone_scenario, tmp_path, capsys):
    sc = replace(drone_scenario, cost=L1InputCost())
    indices = sc.normal_form.all_indices
    inst = instantiate(planner_for(sc).rows(0, indices), sc.x0, 0.15)
    path = write_model(inst, sc.cost, tmp_path / "l1.mps")
    assert abs(solve_file(path) - plan(sc, 0, sc.x0, indices, 0.15).cost) <= 1e-6
    with pytest.raises(ValueError, match="extension"):
        write_model(inst, sc.cost, tmp_path / "model.txt")
    with pytest.raises(ValueError, match="no folder"):
        write_model(inst, sc.cost, tmp_path / "missing" / "model.lp")
    code = main(["plan", str(ROOT / "scenarios" / "drone.toml"), "--write-model",
                 str(tmp_path / "model.txt")])
    assert code == 2 and "--write-model" in capsys.readouterr().err
