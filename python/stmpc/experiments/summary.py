"""Summaries of a sweep's records: one row per cell (Table-I figures) and its Markdown table."""


from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from stmpc.experiments.grid import MODES
from stmpc.io.results_db import (
    RunRecord,
    format_events,
    sort_records,
)

CELL_COLUMNS = ("mode", "robust_first_step", "disturbance", "K", "T_max")


def summarize_cells(records: Iterable[RunRecord]) -> list[dict[str, Any]]:
    """Per cell (the :data:`CELL_COLUMNS` of the records), over its runs sorted by seed
    (cells ordered by mode, robust first step on before off, disturbance, T_max, K):

    ``runs``; ``mean_interval`` τ̄ — the mean over runs of each run's mean trigger interval
    (DESIGN.md §4, Table I); ``samples`` mean observations per run; ``mean_cost`` and
    ``std_cost`` (population std); ``satisfaction_rate``; ``min_robustness``; ``events``
    counts by kind over all runs (``"kind:n;…"``); ``runs_with_infeasible``.
    """
    groups: dict[tuple, list[RunRecord]] = {}
    for record in sort_records(records):
        groups.setdefault(tuple(getattr(record, c) for c in CELL_COLUMNS), []).append(record)
    def order(item: tuple[tuple, list[RunRecord]]) -> tuple:
        mode, robust, disturbance, K, T_max = item[0]
        rank = MODES.index(mode) if mode in MODES else len(MODES)
        return (rank, mode, not robust, disturbance, T_max, K)

    out = []
    for cell, group in sorted(groups.items(), key=order):
        events = [kind for r in group for kind, n in r.event_counts.items() for _ in range(n)]
        costs = np.array([r.cost for r in group])
        out.append({
            **dict(zip(CELL_COLUMNS, cell, strict=True)),
            "runs": len(group),
            "mean_interval": float(np.mean([r.mean_interval for r in group])),
            "samples": float(np.mean([r.samples for r in group])),
            "mean_cost": float(np.mean(costs)),
            "std_cost": float(np.std(costs)),
            "satisfaction_rate": float(np.mean([r.satisfied for r in group])),
            "min_robustness": float(np.min([r.robustness for r in group])),
            "events": format_events(events),
            "runs_with_infeasible": sum("infeasible" in r.event_counts for r in group),
        })
    return out


def format_summary_table(summary: Sequence[Mapping[str, Any]]) -> str:
    """A Markdown table of :func:`summarize_cells` rows."""
    header = ["mode", "robust 1st step", "disturbance", "T_max", "K", "runs", "τ̄", "samples",
              "mean cost", "std cost", "satisfied", "events"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in summary:
        cells = [row["mode"], "on" if row["robust_first_step"] else "off", row["disturbance"],
                 str(row["T_max"]), f"{row['K']:g}", str(row["runs"]),
                 f"{row['mean_interval']:.2f}", f"{row['samples']:.2f}",
                 f"{row['mean_cost']:.4f}", f"{row['std_cost']:.4f}",
                 f"{100 * row['satisfaction_rate']:.0f}%", row["events"] or "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
