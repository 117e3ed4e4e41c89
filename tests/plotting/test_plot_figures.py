"""Trajectory and cost figures: what is drawn matches the data, PNGs are written headless."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Rectangle

from stmpc.plotting import plot_cost_vs_threshold, plot_trajectories
from stmpc.plotting.trajectory import region_label, run_arrays

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def fake_run(seed: int, rng: np.random.Generator, triggers: list[int]) -> dict:
    z = 6.0 + np.cumsum(rng.uniform(0.0, 0.8, 21))
    return {"seed": seed, "states": np.c_[z, rng.normal(size=21)].tolist(),
            "trigger_times": triggers}


def test_trajectory_plot_draws_regions_lines_and_trigger_dots(drone, tmp_path):
    rng = np.random.default_rng(7)
    runs = [fake_run(1, rng, [0, 5, 10, 15]), fake_run(2, rng, [0, 3, 6, 9, 12, 14, 16, 18])]
    fig = plot_trajectories(drone, runs, ylabel="altitude z [m]")
    (ax,) = fig.axes
    boxes = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(boxes) == 4  # A1, A2, A3_1, A3_2, one window each
    spans = sorted((p.get_x(), p.get_width(), p.get_y(), p.get_height()) for p in boxes)
    assert spans == [(0, 8, 5.0, 10.0), (0, 8, 12.0, 2.0), (12, 8, 11.0, 4.0),
                     (12, 8, 13.0, 10.0)]
    lines = ax.get_lines()
    assert len(lines) == 2
    for line, run in zip(lines, runs, strict=True):
        np.testing.assert_array_equal(line.get_ydata(), np.asarray(run["states"])[:, 0])
        assert list(line.get_markevery()) == run["trigger_times"]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"A1", "A2", "$A3_{1}$", "$A3_{2}$"} <= set(legend)
    assert "run 2: 8 samples (dots)" in legend
    assert ax.get_xlabel() == "time step t" and ax.get_ylabel() == "altitude z [m]"
    fig.savefig(tmp_path / "traj.png")
    assert (tmp_path / "traj.png").read_bytes()[:8] == PNG_MAGIC


def test_run_arrays_accepts_dicts_and_objects():
    class Run:
        states = np.zeros((3, 2))
        trigger_times = (0, 2)

    for run in (Run(), {"states": [[0, 0], [0, 0], [0, 0]], "trigger_times": [0, 2]}):
        states, triggers = run_arrays(run)
        assert states.shape == (3, 2) and triggers.tolist() == [0, 2]


def test_region_label_subscripts():
    assert region_label("A3_1") == "$A3_{1}$"
    assert region_label("A1") == "A1"


def test_cost_plot_series_band_and_reference(tmp_path):
    points = [{"K": k, "mean_cost": 1 + k, "std_cost": 0.1, "runs": 5}
              for k in (0.5, 0.0, 0.25)]
    reference = [{"K": k, "mean_cost": 0.9} for k in (0.0, 0.25, 0.5)]
    fig = plot_cost_vs_threshold({"on": points, "off": points[:2]}, reference=reference,
                                 xlabel="threshold K [m]")
    (ax,) = fig.axes
    lines = {line.get_label(): line for line in ax.get_lines()}
    on = lines["on (mean, band ± 1 std)"]
    np.testing.assert_array_equal(on.get_xdata(), [0.0, 0.25, 0.5])  # sorted by K
    np.testing.assert_array_equal(on.get_ydata(), [1.0, 1.25, 1.5])
    assert lines["periodic MPC"].get_linestyle() == "--"
    np.testing.assert_array_equal(lines["periodic MPC"].get_ydata(), [0.9, 0.9, 0.9])
    band = ax.collections[0].get_paths()[0].vertices
    assert np.isclose(band[:, 1].max(), 1.6) and np.isclose(band[:, 1].min(), 0.9)
    (off,) = ax.containers
    assert off.get_label() == "off (mean, bars ± 1 std)"
    data_line, _, (bars,) = off.lines
    np.testing.assert_array_equal(data_line.get_ydata(), [1.0, 1.5])
    np.testing.assert_allclose([seg[:, 1] for seg in bars.get_segments()],
                               [[0.9, 1.1], [1.4, 1.6]])
    fig.savefig(tmp_path / "cost.png")
    assert (tmp_path / "cost.png").read_bytes()[:8] == PNG_MAGIC


def test_cost_plot_scalar_reference_is_a_horizontal_line():
    fig = plot_cost_vs_threshold([{"K": 0.0, "mean_cost": 1.0}, {"K": 1.0, "mean_cost": 2.0}],
                                 reference=1.5)
    ref = fig.axes[0].get_lines()[-1]
    assert list(ref.get_ydata()) == [1.5, 1.5]
