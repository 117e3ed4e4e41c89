"""The Table I, Fig. 1 and Fig. 2 scripts: small runs into a temporary folder, and their
table and selection logic on hand-made inputs."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from stmpc.io.cache import load_or_compute

ROOT = Path(__file__).resolve().parents[2]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(f"script_{name}", ROOT / "scripts" /
                                                  f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory, drone):
    directory = tmp_path_factory.mktemp("stmpc-cache")
    load_or_compute(drone, directory)
    return directory


# --------------------------------------------------------------------------- Table I
def summary_row(mode, robust, K, T_max, tau, cost=1.0, events="", sat=1.0):
    return {"mode": mode, "robust_first_step": robust, "disturbance": "uniform", "K": K,
            "T_max": T_max, "runs": 20, "mean_interval": tau, "samples": 20 / tau,
            "mean_cost": cost, "std_cost": 0.1, "satisfaction_rate": sat,
            "min_robustness": 0.0, "events": events,
            "runs_with_infeasible": 1 if "infeasible" in events else 0}


def test_table_rows_and_markdown_from_a_hand_made_summary():
    table1 = load_script("run_table1")
    summary = []
    for robust in (True, False):
        for T_max, K, tau in table1.PAPER_TABLE:
            summary.append(summary_row("self_triggered", robust, K, T_max,
                                       tau * (1.1 if robust else 1.0),
                                       events="" if robust else "infeasible:3;violation:1",
                                       sat=1.0 if robust else 0.95))
    for K in sorted({K for _, K, _ in table1.PAPER_TABLE}):
        summary.append(summary_row("periodic", True, K, 1, 1.0, cost=0.5))
        summary.append(summary_row("open_loop", True, K, 20, 20.0, cost=0.7))
    rows = table1.table_rows(summary, 20)
    assert len(rows) == 16 + 2 * 5
    first = rows[0]
    assert (first["T_max"], first["K"], first["tau_paper"]) == (5, 0.3, 5.0)
    assert first["diff_pct"] == pytest.approx(10.0)
    paper_mode = rows[8]
    assert paper_mode["robust_first_step"] is False and paper_mode["diff_pct"] == 0.0
    assert paper_mode["infeasible_events"] == 3
    text = table1.format_markdown(rows, runs=20, disturbance="uniform", wall_time=3.0,
                                  workers=2)
    assert "| 5 | 0.15 | 4.08 | 4.49 | +10.0% | 4.08 | +0.0% | 100% / 95% |" in text
    assert "3 (1 runs)" in text and "violation:1" in text
    assert "| 0.001 | 20.00 | 0.5000 | 100% | 1.00 | 0.7000 | 100% | 0 / 0 |" in text


def test_table1_interval_option_selects_the_column_sets(drone):
    table1 = load_script("run_table1")
    assert table1.parse_interval("0.3:run,1.2:plan") == table1.BOTH_INTERVAL_CONFIGS
    assert table1.parse_interval("0.3:run") == table1.INTERVAL_CONFIGS
    assert table1.parse_interval("") == ()
    assert table1.parser().parse_args([]).interval == table1.INTERVAL_CONFIGS
    modes = {c.key_mode for c in table1.table_sweep(drone, 1, "uniform",
                                                    interval=table1.BOTH_INTERVAL_CONFIGS).cells}
    assert {"interval_aware(0.3,run)", "interval_aware(1.2)"} <= modes


def test_table1_script_small_run(tmp_path, cache_dir):
    table1 = load_script("run_table1")
    code = table1.main(["--runs", "1", "--workers", "2", "--out", str(tmp_path),
                        "--cache-dir", str(cache_dir), "--no-progress"])
    assert code == 0
    with open(tmp_path / "table1.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 26 + 8 * len(table1.INTERVAL_CONFIGS)
    assert tuple(rows[0]) == table1.CSV_COLUMNS
    assert {r["controller"] for r in rows[26:]} == {"interval_aware(0.3,run)"}
    periodic = [r for r in rows if r["controller"] == "periodic"]
    assert {float(r["samples"]) for r in periodic} == {20.0}
    text = (tmp_path / "table1.md").read_text()
    for T_max, K, tau in table1.PAPER_TABLE:
        assert f"| {T_max} | {K:g} | {tau:.2f} |" in text
    assert "### Plan for the interval" in text
    assert (tmp_path / "table1_runs.csv").exists()


# --------------------------------------------------------------------------- Fig. 1
def test_witness_instant_and_the_late_early_choice(drone):
    fig1 = load_script("run_fig1")
    form = drone.normal_form
    i = fig1.last_until(form)
    assert (form.subtasks[i].a, form.subtasks[i].b) == (12, 20)

    def states(z_from_12):
        z = np.full(21, 13.0)
        z[12:] = z_from_12
        return np.c_[z, np.zeros(21)]

    early = states([14.0] * 9)  # in A3_1 ∩ A3_2 at 12
    late = states([18.0] * 5 + [14.5] * 4)  # in A3_1 throughout, A3_2 first at 17
    never = states([18.0] * 9)
    broken = states([18.0, 12.0] + [14.0] * 7)  # leaves A3_1 at 13 before reaching
    assert fig1.witness_instant(form, i, early) == 12
    assert fig1.witness_instant(form, i, late) == 17
    assert fig1.witness_instant(form, i, never) is None
    assert fig1.witness_instant(form, i, broken) is None
    runs = [{"seed": 0, "states": early, "trigger_times": [0, 5, 10, 15]},
            {"seed": 1, "states": late, "trigger_times": [0, 5, 10, 12, 13, 14, 15, 16]},
            {"seed": 2, "states": late, "trigger_times": [0, 5, 10, 15, 16]},
            {"seed": 3, "states": early, "trigger_times": [0, 4, 8, 12, 16]}]
    late_run, early_run = fig1.choose_pair(runs, form)
    assert (late_run["seed"], early_run["seed"]) == (1, 0)
    assert fig1.target_of(drone, i) == "A3_2"


def test_fig1_script_writes_both_panels(tmp_path, cache_dir):
    fig1 = load_script("run_fig1")
    assert fig1.main(["--candidates", "3", "--workers", "1", "--out", str(tmp_path),
                      "--cache-dir", str(cache_dir)]) == 0
    for name in ("fig1a.png", "fig1b.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC


# --------------------------------------------------------------------------- Fig. 2
def test_fig2_thresholds_are_exact_decimals():
    fig2 = load_script("run_fig2")
    grid = fig2.thresholds(11, 0.5)
    assert grid == [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]


def test_fig2_script_small_run(tmp_path, cache_dir, capsys):
    fig2 = load_script("run_fig2")
    argv = ["--runs", "2", "--points", "3", "--workers", "2", "--out", str(tmp_path),
            "--cache-dir", str(cache_dir), "--no-progress"]
    assert fig2.main(argv) == 0
    assert "18 runs (18 simulated, 0 resumed)" in capsys.readouterr().out
    assert fig2.main([*argv, "--resume"]) == 0
    assert "18 runs (0 simulated, 18 resumed)" in capsys.readouterr().out
    assert (tmp_path / "fig2.png").read_bytes()[:8] == PNG_MAGIC
    with open(tmp_path / "fig2.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 3 * 3  # on, off, periodic at K = 0, 0.25, 0.5
    assert sorted({float(r["K"]) for r in rows}) == [0.0, 0.25, 0.5]
