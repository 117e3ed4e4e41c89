"""Feasible-set pictures: exact projections, the rebuilt belief, panels and the command."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.patches import Polygon

from stmpc.cli import main
from stmpc.control.closed_loop import RunOptions, SelfTriggeredController
from stmpc.geometry.polytope import HPolytope
from stmpc.plotting import sets as set_plots
from stmpc.plotting.sets import belief_at, plot_feasible_sets, projected_polygon

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _area(V: np.ndarray) -> float:
    x, y = V[:, 0], V[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def test_projection_of_a_box_and_of_a_simplex_by_hand(monkeypatch):
    box = HPolytope.box(np.array([0.0, -1.0, 2.0]), np.array([1.0, 1.0, 5.0]))
    V = projected_polygon(box, (0, 2))
    assert sorted(map(tuple, np.round(V, 12))) == [(0, 2), (0, 5), (1, 2), (1, 5)]
    # {x >= 0, x1 + x2 + x3 + x4 <= 1} in R^4 projects onto the unit triangle
    A = np.vstack([-np.eye(4), np.ones((1, 4))])
    simplex = HPolytope(A, np.r_[np.zeros(4), 1.0])
    exact = projected_polygon(simplex, (1, 3))
    assert len(exact) == 3 and _area(exact) == pytest.approx(0.5)
    # the support-function fallback is an outer polygon, close to the exact one
    monkeypatch.setattr(set_plots, "MAX_VERTEX_ENUMERATION_DIM", 0)
    outer = projected_polygon(simplex, (1, 3))
    assert 0.5 - 1e-9 <= _area(outer) <= 0.5 * 1.01
    empty = HPolytope(np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]), np.array([-1.0, 0.0]))
    monkeypatch.setattr(set_plots, "MAX_VERTEX_ENUMERATION_DIM", 6)
    assert projected_polygon(empty, (0, 1)).shape == (0, 2)


@pytest.fixture(scope="module")
def drone_run(drone, tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    controller = SelfTriggeredController(drone, cache_dir=str(cache))
    return controller.feasible_sets, controller.run(RunOptions("uniform", 4))


def test_belief_holds_the_true_state_between_triggers(drone, drone_run):
    _, run = drone_run
    triggers = list(run.trigger_times)
    for t in range(1, drone.horizon + 1):
        t_s, pieces = belief_at(drone, run, t)
        assert t_s == max(s for s in triggers if s < t)
        holding = [p for p in pieces if p.polytope.contains(run.states[t], tol=1e-7)]
        assert holding, t
    _, (piece,) = belief_at(drone, run, 0)
    np.testing.assert_array_equal(piece.point, drone.x0)


def test_one_panel_per_remaining_set_with_its_members(drone, drone_run):
    sets, run = drone_run
    t = 3
    fig = plot_feasible_sets(drone, sets, t, run=run.to_dict())
    remaining = drone.normal_form.remaining_sets(t)
    panels = [a for a in fig.axes if a.get_title()]
    assert len(panels) == len(remaining)
    titles = {a.get_title() for a in panels}
    for indices in remaining:
        members = sets.get(t, indices)
        label = "{" + ", ".join(str(i) for i in sorted(indices)) + "}"
        title = next(x for x in titles if label.replace("{", r"\{").replace("}", r"\}") in x)
        ax = next(a for a in panels if a.get_title() == title)
        blue = [p for p in ax.patches if isinstance(p, Polygon) and p.get_zorder() == 1]
        assert len(blue) == len(members) and f"{len(members)} member" in title
        for patch, member in zip(blue, members, strict=True):
            corners = patch.get_xy()
            assert np.all(member.A @ corners[:-1].T <= member.b[:, None] + 1e-6)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("belief at t = 3 (predicted from t = 0)" in x for x in legend)


def test_plot_sets_command(drone, drone_run, tmp_path, capsys):
    _, run = drone_run
    results = tmp_path / "run.json"
    results.write_text(json.dumps({"scenario": {"name": "drone",
                                                "model_hash": drone.model_hash()},
                                   "runs": [run.to_dict()]}))
    out = tmp_path / "sets.png"
    assert main(["plot-sets", "drone", "--t", "7", "--run", str(results), "--dims", "z,vz",
                 "--out", str(out), "--cache-dir", str(tmp_path / "c")]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert "t = 7" in capsys.readouterr().out
    assert main(["plot-sets", "planar", "--t", "3", "--run", str(results),
                 "--out", str(out)]) == 2
    assert "another model" in capsys.readouterr().err
    assert main(["plot-sets", "drone", "--t", "21", "--out", str(out)]) == 2
    assert main(["plot-sets", "drone", "--t", "1", "--dims", "z,w", "--out", str(out)]) == 2
    assert "'w' is not a state" in capsys.readouterr().err
