"""Update cells and current-instant constraints as polyhedra (DESIGN.md §1, §3.1–3.2)."""

from __future__ import annotations

import numpy as np

from stmpc.reach.task_geometry import TaskGeometry, disjoint_complement
from stmpc.spec.normal_form import normalize
from stmpc.spec.parser import parse_state_formula, parse_task
from stmpc.spec.regions import region_of


def test_disjoint_complement_partitions_the_outside():
    names = ("x", "y")
    region = region_of(parse_state_formula("(x in [0, 1] & y in [0, 1]) | x >= 3", names), 2)
    parts = disjoint_complement(region)
    rng = np.random.default_rng(0)
    points = rng.uniform(-2, 5, size=(5000, 2))
    inside_counts = np.sum([p.contains(points, tol=-1e-9) for p in parts], axis=0)  # interiors
    outside = ~region.holds(points)
    margin = np.minimum.reduce([np.abs(points[:, 0]), np.abs(points[:, 0] - 1),
                                np.abs(points[:, 1]), np.abs(points[:, 1] - 1),
                                np.abs(points[:, 0] - 3)])
    clear = margin > 1e-6
    assert np.all(inside_counts[outside & clear] == 1)
    assert np.all(inside_counts[~outside & clear] == 0)


def test_update_cells_agree_with_update_on_random_points():
    names = ("x", "y")
    task = parse_task("F[0,4] (x in [1,2] & y in [1,2]) & (y >= 0) U'[2,5] (x >= 3 | y >= 3)"
                      " & G[0,5] (x in [-5, 5])", names)
    form = normalize(task, 2, 5)
    geometry = TaskGeometry(form)
    rng = np.random.default_rng(1)
    for t in range(6):
        for indices in form.remaining_sets(t):
            cells = geometry.update_cells(indices, t)
            for x in rng.uniform(-1, 4, size=(300, 2)):
                holding = [c.outcome for c in cells if c.polytope.contains(x, tol=-1e-7)]
                if not holding:  # on a boundary: skip (measure zero)
                    continue
                assert set(holding) == {form.update(indices, x, t)}


def test_drop_cells_only_restrict_the_dropped_witnesses(drone):
    geometry = TaskGeometry(drone.normal_form)
    cells = geometry.drop_cells(frozenset({0, 1, 2}), 3)
    outcomes = sorted(sorted(c.outcome) for c in cells)
    assert outcomes == [[0, 1, 2], [1, 2]]
    keep = next(c for c in cells if c.outcome == frozenset({0, 1, 2}))
    assert keep.polytope.n_constraints == 0  # no complement constraint
    # At b = 8 the G sub-task expires in every cell.
    assert {c.outcome for c in geometry.drop_cells(frozenset({0, 1, 2}), 8)} == {
        frozenset({0, 2}), frozenset({2})}


def test_current_constraints_of_the_drone(drone):
    geometry = TaskGeometry(drone.normal_form)
    (member,) = geometry.current_constraints(frozenset({0, 1, 2}), 3)  # G band, F keeps `true`
    assert member.contains(np.array([5.0, 0.0])) and not member.contains(np.array([4.9, 0.0]))
    (member,) = geometry.current_constraints(frozenset({2}), 15)  # keep z in [13, 23]
    assert member.contains(np.array([13.0, 0.0])) and not member.contains(np.array([12.9, 0.0]))
    (member,) = geometry.current_constraints(frozenset(), 15)
    assert member.n_constraints == 0
