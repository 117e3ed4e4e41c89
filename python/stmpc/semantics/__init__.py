"""Robust semantics of tasks on trajectories (space robustness, DESIGN.md §1)."""

from stmpc.semantics.robustness import (
    always_value,
    eventually_value,
    part_robustness,
    remaining_robustness,
    remaining_robustness_batch,
    remaining_robustness_offset,
    state_trace,
    subtask_robustness,
    task_robustness,
    task_robustness_batch,
    until_value,
)

__all__ = [
    "always_value",
    "eventually_value",
    "part_robustness",
    "remaining_robustness",
    "remaining_robustness_batch",
    "remaining_robustness_offset",
    "state_trace",
    "subtask_robustness",
    "task_robustness",
    "task_robustness_batch",
    "until_value",
]
