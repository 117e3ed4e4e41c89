"""Figures from results only: Fig.-1-style trajectories and the Fig.-2 cost-vs-K plot.

Matplotlib is imported when a figure is made, not on import of this package.
"""

from stmpc.plotting.cost import plot_cost_vs_threshold
from stmpc.plotting.regions import RegionBox, first_state_interval, region_boxes
from stmpc.plotting.trajectory import plot_trajectories, run_arrays

__all__ = [
    "RegionBox",
    "first_state_interval",
    "plot_cost_vs_threshold",
    "plot_trajectories",
    "region_boxes",
    "run_arrays",
]
