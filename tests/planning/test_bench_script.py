"""The planner section of ``scripts/bench.py``: a tiny run prints the table it promises."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(f"script_{name}",
                                                  ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_bench():
    return load_script("bench")


def test_planner_section_prints_medians_costs_and_ratio(capsys):
    bench = load_bench()
    code = bench.main(["--section", "planner", "--K", "0.15", "--repeats", "3",
                       "--scip-repeats", "1", "--no-families"])
    out = capsys.readouterr().out
    assert code == 0
    assert "cores" in out and "median" in out and "IQR" in out
    lines = [line.split() for line in out.splitlines()]
    bnb = [row for row in lines if row[:2] == ["0.15", "bnb"]]
    scip = [row for row in lines if row[:2] == ["0.15", "scip"]]
    assert bnb and scip
    assert abs(float(bnb[0][-1]) - 0.932803) < 1e-6
    assert abs(float(scip[0][-1]) - 0.932803) < 1e-6
    assert any(row[:2] == ["0.15", "ratio"] for row in lines)


def test_planner_families_print_bnb_and_scip_with_equal_costs(capsys):
    bench = load_bench()
    code = bench.main(["--section", "planner", "--K", "0.15", "--repeats", "1",
                       "--scip-repeats", "0", "--subtasks", "2", "--horizons", "20",
                       "--budget", "0", "--scip-time-limit", "20", "--l1-subtasks",
                       "--l1-horizons", "--loop-runs", "1", "--quick"])
    out = capsys.readouterr().out
    assert code == 0
    assert "sub-task family" in out and "horizon family" in out
    rows = {line.split()[0]: line.split() for line in out.splitlines()
            if line.split() and line.split()[0] in ("2", "20") and len(line.split()) >= 10}
    assert set(rows) == {"2", "20"}
    for row in rows.values():
        assert abs(float(row[5]) - float(row[8])) < 1e-5  # bnb cost = SCIP cost
    assert abs(float(rows["20"][5]) - 0.932803) < 1e-6  # the drone at T = 20 is the drone


def test_sections_are_a_registry():
    bench = load_bench()
    assert "planner" in bench.SECTIONS
    assert bench.build_parser().parse_args(["--section", "planner"]).section == ["planner"]


def test_baseline_revision_is_timed_on_the_same_instances(capsys):
    bench = load_bench()
    rows = bench._family_rows("T", [20], bench.drone_horizon, bench.build_parser().parse_args(
        ["--repeats", "1", "--budget", "0", "--scip-time-limit", "0", "--baseline", "HEAD"]))
    bench._print_family("horizon", "T", rows)
    out = capsys.readouterr().out
    assert "base/new" in out and "!cost" not in out
    (size, _, _, _, _, _, cpu, base), = rows
    assert size == 20 and cpu["median"] > 0
    wall, base_cpu, nodes, cost = base
    assert abs(cost - 0.932803) < 1e-6 and nodes > 0 and wall > 0 and base_cpu > 0


def test_proof_transfer_script_counts_the_certificates_that_still_prove(capsys):
    module = load_script("proof_transfer")
    assert module.main(["--subtasks", "2", "--runs", "1"]) == 0
    out = capsys.readouterr().out
    counts = {}
    for line in out.splitlines():
        if "still proved" in line:
            kind = "infeasible" if "infeasible" in line else "bounded"
            head, tail = line.split(":", 1)[1].split(", still proved at t':")
            counts[kind] = (int(head), int(tail))
    assert set(counts) == {"infeasible", "bounded"}
    for total, proved in counts.values():
        assert 0 < total and 0.9 * total <= proved <= total
    assert "exit -1" in out
