"""The command line: help and version, `check` summaries, `plan` results and exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stmpc import __version__
from stmpc.cli import EXIT_ERROR, EXIT_INFEASIBLE, EXIT_OK, main

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
DRONE = str(SCENARIOS / "drone.toml")
PLANAR = str(SCENARIOS / "planar.toml")

# Reference optimal Problem-1 costs of the drone at t = 0 (DESIGN.md §4).
DRONE_COSTS = {0.001: 0.814907, 0.15: 0.932803, 0.3: 1.075678, 0.5: 1.303932}


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def plan_json(capsys, *argv: str) -> tuple[int, dict]:
    code, out, err = run(capsys, "plan", *argv, "--json")
    assert err == ""
    return code, json.loads(out)


# --------------------------------------------------------------------------- help, version
def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"stmpc {__version__}"


def test_python_dash_m_runs_the_same_command_line():
    done = subprocess.run([sys.executable, "-m", "stmpc", "--version"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.strip() == f"stmpc {__version__}"


def test_help_lists_the_commands_and_examples(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    out = capsys.readouterr().out
    assert info.value.code == 0
    for text in ("check", "plan", "examples:", "stmpc plan scenarios/drone.toml", "exit codes"):
        assert text in out


@pytest.mark.parametrize("command", ["check", "plan"])
def test_subcommand_help_has_examples(capsys, command):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "examples:" in out and f"stmpc {command} scenarios/" in out


def test_no_command_prints_help_and_fails(capsys):
    code, out, err = run(capsys)
    assert code == EXIT_ERROR and out == "" and "usage: stmpc" in err


@pytest.mark.parametrize("argv", [["plan", DRONE, "--K", "-1"], ["plan", DRONE, "--K", "nan"],
                                  ["plan", DRONE, "--K", "abc"], ["plan", DRONE, "--t", "x"],
                                  ["plan", DRONE, "--t", "-1"], ["plan", DRONE, "--solver", "x"],
                                  ["plan", DRONE, "--time-limit", "0"], ["frobnicate"]])
def test_usage_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert "error:" in capsys.readouterr().err


# --------------------------------------------------------------------------- check
def test_check_drone_prints_the_normal_form(capsys):
    code, out, err = run(capsys, "check", DRONE)
    assert code == EXIT_OK and err == ""
    assert "states     z, vz  (n = 2)" in out
    assert "X          box [0, 100] x [-5, 5]  (z, vz)" in out
    assert "normal form: 3 sub-tasks" in out
    assert "0  U' [0, 8]    (true) U' (z in [12, 14])" in out
    assert "1  G  [0, 8]    z in [5, 15]" in out
    assert "2  U' [12, 20]  (z in [13, 23]) U' (z in [11, 15])" in out
    # By hand: t=0 {0,1,2}; t=1..8 {0,1,2},{1,2}; t=9..12 {2}; t=13..20 {2},{}: 1+16+4+16.
    assert "remaining sets: 37 over t = 0..20 (at most 2 at one instant)" in out
    assert "controller K = 0.15, T_max = 5, robust first step on" in out


def test_check_planar(capsys):
    code, out, _ = run(capsys, "check", PLANAR)
    assert code == EXIT_OK
    assert "states     px, py, vx, vy  (n = 4)" in out
    assert "inputs     ax, ay  (m = 2)" in out
    assert "normal form: 3 sub-tasks" in out


def test_check_shows_a_general_polytope(capsys, tmp_path):
    text = Path(DRONE).read_text().replace(
        "[sets.U]\nlower = [-2.5]\nupper = [2.5]", "[sets.U]\nA = [[2.0], [-1.0]]\nb = [5.0, 2.5]"
    )
    path = tmp_path / "poly.toml"
    path.write_text(text)
    code, out, _ = run(capsys, "check", str(path))
    assert code == EXIT_OK and "U          polytope with 2 constraints in R^1" in out


@pytest.mark.parametrize(
    ("cost", "line"),
    [
        ('{type = "quadratic", R = [[2.0]]}',
         "cost       quadratic, sum_k u_k' R u_k (R = [[2.0]])"),
        ('"l1"', "cost       l1, sum_k r . |u_k|"),
        ('{type = "l1", weights = [0.5]}', "cost       l1, sum_k r . |u_k| (r = [0.5])"),
    ],
)
def test_check_shows_the_cost(capsys, tmp_path, cost, line):
    path = tmp_path / "cost.toml"
    path.write_text(Path(DRONE).read_text().replace('cost = "quadratic"', f"cost = {cost}"))
    code, out, _ = run(capsys, "check", str(path))
    assert code == EXIT_OK and line in out.splitlines()


def test_scenario_error_goes_to_stderr_with_exit_2(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(Path(DRONE).read_text().replace("T_max = 5", "T_max = 0"))
    for command in ("check", "plan"):
        code, out, err = run(capsys, command, str(path))
        assert code == EXIT_ERROR and out == ""
        assert err == f"stmpc {command}: error: controller.T_max: must be >= 1, got 0\n"


def test_missing_file_exit_2_without_traceback():
    done = subprocess.run([sys.executable, "-m", "stmpc", "check", "no/such.toml"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == EXIT_ERROR
    assert "no/such.toml: no such scenario file" in done.stderr
    assert "Traceback" not in done.stderr


# --------------------------------------------------------------------------- plan
@pytest.mark.parametrize("K", [0.001, 0.15, 0.3, 0.5])
def test_plan_drone_reaches_the_reference_cost(capsys, drone, K):
    code, record = plan_json(capsys, DRONE, "--K", str(K))
    assert code == EXIT_OK
    assert record["status"] == "optimal" and record["feasible"] is True
    assert record["cost"] == pytest.approx(DRONE_COSTS[K], abs=2e-6)
    assert record["robustness"] >= K - 1e-7
    # invariants of the returned plan: shapes, U, the dynamics and the cost
    inputs, states = np.array(record["inputs"]), np.array(record["states"])
    assert inputs.shape == (20, 1) and states.shape == (21, 2)
    assert np.all(np.abs(inputs) <= 2.5 + 1e-9)
    np.testing.assert_allclose(states, drone.system.simulate(drone.x0, inputs), atol=1e-9)
    assert record["cost"] == pytest.approx(float(np.sum(inputs**2)), abs=1e-9)
    assert record["indices"] == [0, 1, 2] and record["t"] == 0


def test_plan_drone_human_output(capsys):
    code, out, err = run(capsys, "plan", DRONE)
    assert code == EXIT_OK and err == ""
    assert "status      optimal" in out
    assert "cost        0.932803" in out
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.split() == ["t", "u", "z", "vz"])
    table = lines[header + 1:]
    assert len(table) == 21
    assert table[0].split()[0] == "0" and table[0].split()[2:] == ["6.0000", "0.0000"]
    assert table[-1].split()[:2] == ["20", "-"]  # no input at the last instant


def test_plan_with_scip_agrees_with_the_default_solver(capsys):
    _, default = plan_json(capsys, DRONE, "--K", "0.15")
    code, scip = plan_json(capsys, DRONE, "--K", "0.15", "--solver", "scip")
    assert code == EXIT_OK and scip["solver"] == "scip"
    assert scip["cost"] == pytest.approx(default["cost"], abs=1e-5)


def test_plan_infeasible_exit_1_with_the_largest_robustness(capsys):
    # the largest feasible K from x0 is 1.0 (DESIGN.md §4)
    code, out, _ = run(capsys, "plan", DRONE, "--K", "1.2")
    assert code == EXIT_INFEASIBLE
    assert "infeasible  no input sequence reaches robustness 1.2" in out
    assert "the largest reachable robustness is 1.000000" in out
    code, record = plan_json(capsys, DRONE, "--K", "1.2")
    assert code == EXIT_INFEASIBLE and record["feasible"] is False
    assert record["max_robustness"] == pytest.approx(1.0, abs=1e-6)


def test_plan_at_a_later_instant_drops_expired_subtasks(capsys):
    code, record = plan_json(capsys, DRONE, "--t", "9")
    assert record["indices"] == [2]  # F[0,8] and G[0,8] have ended before t = 9
    assert np.array(record["inputs"]).shape == (11, 1)
    # From x = [6, 0] at t = 9, three steps of u <= 2.5 with vz <= 5 reach at most
    # z = 6 + 1.25 + 2.5 + 2.5 = 12.25 at t = 12, where (z in [13,23]) U'[12,20] ... needs
    # z >= 13: infeasible, and the best robustness is 12.25 - 13 = -0.75.
    assert code == EXIT_INFEASIBLE
    assert record["max_robustness"] == pytest.approx(-0.75, abs=1e-6)


def test_plan_past_the_horizon_is_an_error(capsys):
    code, out, err = run(capsys, "plan", DRONE, "--t", "20")
    assert code == EXIT_ERROR and out == ""
    assert "--t 20 is not an instant to plan at: need 0 <= t < T = 20" in err


@pytest.mark.parametrize("K", [0.15, 0.3])
def test_plan_planar_is_feasible(capsys, planar, K):
    code, record = plan_json(capsys, PLANAR, "--K", str(K))
    assert code == EXIT_OK
    inputs, states = np.array(record["inputs"]), np.array(record["states"])
    assert inputs.shape == (15, 2) and states.shape == (16, 4)
    np.testing.assert_allclose(states, planar.system.simulate(planar.x0, inputs), atol=1e-9)
    assert record["robustness"] >= K - 1e-7
    assert record["cost"] > 0.0


def test_plan_planar_largest_margin_agrees_between_solvers(capsys):
    # The witness of the final U' needs py >= 3 + K and py <= 4 - K, so K <= 0.5 by geometry;
    # the bounded inputs make K = 0.4 infeasible, and both solvers find the same largest margin.
    code, bnb = plan_json(capsys, PLANAR, "--K", "0.4", "--solver", "bnb")
    assert code == EXIT_INFEASIBLE
    _, scip = plan_json(capsys, PLANAR, "--K", "0.4", "--solver", "scip")
    assert 0.3 < bnb["max_robustness"] < 0.4
    assert bnb["max_robustness"] == pytest.approx(scip["max_robustness"], abs=1e-6)
