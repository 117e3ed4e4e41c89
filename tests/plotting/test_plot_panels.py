"""Multi-panel trajectory plots: any state, the inputs, distinct colours, legends, units."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.colors import to_hex

from stmpc.cli import main
from stmpc.plotting import plot_trajectories
from stmpc.plotting.regions import state_interval
from stmpc.plotting.trajectory import run_colours
from stmpc.spec.parser import parse_state_formula

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def fake_runs(count: int, steps: int = 20) -> list[dict]:
    rng = np.random.default_rng(3)
    runs = []
    for seed in range(count):
        z = 6.0 + np.cumsum(rng.uniform(0.0, 0.8, steps + 1))
        runs.append({"seed": seed, "states": np.c_[z, rng.normal(size=steps + 1)].tolist(),
                     "inputs": rng.uniform(-1, 1, (steps, 1)).tolist(),
                     "trigger_times": [0, 5, 10, 15]})
    return runs


def test_state_interval_on_any_coordinate():
    names = ("z", "vz")
    assert state_interval(parse_state_formula("vz in [-1, 2]", names), 2, 1) == (-1.0, 2.0)
    assert state_interval(parse_state_formula("vz in [-1, 2]", names), 2, 0) is None
    assert state_interval(parse_state_formula("z + vz <= 1", names), 2, 1) is None


def test_one_panel_per_state_and_input_with_units(drone):
    runs = fake_runs(2)
    fig = plot_trajectories(drone, runs, states=["vz", "z"], inputs=True,
                            units={"z": "m", "vz": "m/s", "u": "m/s^2"})
    axes = fig.axes
    assert [a.get_ylabel() for a in axes] == ["vz [m/s]", "z [m]", "u [m/s^2]"]
    vz_lines = [ln for ln in axes[0].get_lines()]
    np.testing.assert_array_equal(vz_lines[0].get_ydata(), np.asarray(runs[0]["states"])[:, 1])
    z_lines = axes[1].get_lines()
    np.testing.assert_array_equal(z_lines[1].get_ydata(), np.asarray(runs[1]["states"])[:, 0])
    # the z panel carries the drone's regions, the vz panel none (no region is on vz)
    assert len(axes[1].patches) == 4 and len(axes[0].patches) == 0
    # the input staircase holds u_t over [t, t+1): T + 1 points, the last repeated
    step = axes[2].get_lines()[0]
    u = np.asarray(runs[0]["inputs"])[:, 0]
    np.testing.assert_array_equal(step.get_ydata(), np.append(u, u[-1]))
    assert step.get_drawstyle() == "steps-post"
    bounds = sorted(ln.get_ydata()[0] for ln in axes[2].get_lines() if ln.get_linestyle() == "--")
    assert bounds == [-2.5, 2.5]
    assert axes[-1].get_xlabel() == "time step t" and axes[0].get_xlabel() == ""


@pytest.mark.parametrize("count", [1, 5, 6, 10, 11, 30])
def test_run_colours_stay_distinct(count):
    colours = run_colours(count)
    assert len(colours) == count and len({to_hex(c) for c in colours}) == count


def test_many_runs_keep_distinct_colours_and_each_legend_entry_once(drone):
    runs = fake_runs(12)
    for r in runs[6:]:
        r["seed"] = r["seed"] - 6  # labels repeat: "run 0" twice, ...
    fig = plot_trajectories(drone, runs, states=["z", "vz"],
                            labels=[f"run {r['seed']}" for r in runs])
    lines = fig.axes[0].get_lines()
    assert len({to_hex(ln.get_color()) for ln in lines}) == 12
    legends = [a.get_legend() for a in fig.axes if a.get_legend()] + list(fig.legends)
    labels = [t.get_text() for legend in legends for t in legend.get_texts()]
    assert len(labels) == len(set(labels))  # every entry once over the whole figure
    assert {"run 0", "run 5", "A1"} <= set(labels)


def test_unknown_state_and_single_axes(drone):
    with pytest.raises(ValueError, match="unknown state 'h'"):
        plot_trajectories(drone, fake_runs(1), states=["h"])
    from stmpc.plotting.trajectory import new_figure

    fig, ax = new_figure()
    with pytest.raises(ValueError, match="single panel"):
        plot_trajectories(drone, fake_runs(1), states=["z"], inputs=True, ax=ax)


def test_plot_command_with_states_and_inputs(drone, tmp_path, capsys):
    source = dict(drone.source)
    source["system"] = dict(source["system"], units={"z": "m", "vz": "m/s"})
    document = {"scenario": {"source": source, "name": "drone"},
                "controller": {"K": 0.15, "T_max": 5}, "runs": fake_runs(7)}
    results = tmp_path / "runs.json"
    results.write_text(json.dumps(document))
    out = tmp_path / "fig.png"
    assert main(["plot", str(results), "--out", str(out), "--state", "z,vz",
                 "--state", "z", "--inputs", "--run-index", "0", "1", "2", "3", "4", "5", "6"]
                ) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert "7 runs" in capsys.readouterr().out
    # the older spelling still works, with a note; both at once, or a bad index, do not
    assert main(["plot", str(results), "--out", str(out), "--runs", "1", "2"]) == 0
    captured = capsys.readouterr()
    assert "2 runs" in captured.out and "use --run-index" in captured.err
    assert main(["plot", str(results), "--out", str(out), "--runs", "1",
                 "--run-index", "2"]) == 2
    assert "give --run-index only" in capsys.readouterr().err
    assert main(["plot", str(results), "--out", str(out), "--run-index", "7"]) == 2
    assert "--run-index [7]: the file holds 7 runs (0..6)" in capsys.readouterr().err
    assert main(["plot", str(results), "--out", str(out), "--state", "h"]) == 2
    assert "--state h: not a state of drone (states: z, vz)" in capsys.readouterr().err
