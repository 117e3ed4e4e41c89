"""Figures: Fig.-1-style trajectories (any state, the inputs), the Fig.-2 cost-vs-K plot, and
the robust feasible sets with a run's belief (:mod:`stmpc.plotting.sets`).

Matplotlib is imported when a figure is made, not on import of this package.
"""

from stmpc.plotting.cost import plot_cost_vs_threshold
from stmpc.plotting.regions import RegionBox, first_state_interval, region_boxes, state_interval
from stmpc.plotting.sets import belief_at, plot_feasible_sets, projected_polygon
from stmpc.plotting.trajectory import plot_trajectories, run_arrays, run_colours

__all__ = [
    "RegionBox",
    "belief_at",
    "first_state_interval",
    "plot_cost_vs_threshold",
    "plot_feasible_sets",
    "plot_trajectories",
    "projected_polygon",
    "region_boxes",
    "run_arrays",
    "run_colours",
    "state_interval",
]
