"""What a sweep runs: :class:`Cell` (one set of controller settings), :class:`Sweep` (cells ×
seeds) and the resume key of a run (:func:`config_hash`, :func:`run_key`)."""


from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from stmpc.errors import StmpcError
from stmpc.io.results_db import (
    RunKey,
)
from stmpc.problem.cost import cost_key
from stmpc.problem.enums import DISTURBANCE_MODELS as DISTURBANCES
from stmpc.problem.enums import MODES
from stmpc.problem.scenario import BUDGET_BASES, ControllerSettings, Scenario


# --------------------------------------------------------------------------- what to run
@dataclass(frozen=True)
class Cell:
    """One set of controller settings of a sweep: ``mode``, ``robust_first_step`` (DESIGN.md
    §3.7), disturbance model, threshold ``K`` and largest trigger interval ``T_max``.

    ``interval_budget``: ``None`` (the default controller) or the budget ``ε`` of the
    interval-aware one (DESIGN.md §3.10, self-triggered only), relative to ``interval_basis``
    (``"plan"`` or ``"run"``). The run key folds it into the mode (:attr:`key_mode`):
    ``interval_aware(0.1)``, ``interval_aware(0.1,run)``; a cell without it keeps its old key.
    """

    K: float
    T_max: int
    mode: str = "self_triggered"
    robust_first_step: bool = True
    disturbance: str = "uniform"
    interval_budget: float | None = None
    interval_basis: str = "plan"

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise StmpcError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.disturbance not in DISTURBANCES:
            raise StmpcError(f"disturbance must be one of {', '.join(DISTURBANCES)}, "
                             f"got {self.disturbance!r}")
        if not (math.isfinite(self.K) and self.K >= 0):
            raise StmpcError(f"K must be a finite number >= 0, got {self.K!r}")
        if int(self.T_max) != self.T_max or self.T_max < 1:
            raise StmpcError(f"T_max must be an integer >= 1, got {self.T_max!r}")
        if self.interval_budget is not None:
            budget = self.interval_budget
            if self.mode != "self_triggered" or not self.robust_first_step:
                raise StmpcError("an interval budget needs the self_triggered mode with the "
                                 "robust first step")
            if isinstance(budget, bool) or not (math.isfinite(budget) and budget >= 0):
                raise StmpcError(f"interval budget must be a finite number >= 0, got {budget!r}")
            if self.interval_basis not in BUDGET_BASES:
                raise StmpcError(f"interval basis must be one of {', '.join(BUDGET_BASES)}, "
                                 f"got {self.interval_basis!r}")
            object.__setattr__(self, "interval_budget", float(budget))
        object.__setattr__(self, "K", float(self.K))
        object.__setattr__(self, "T_max", int(self.T_max))

    @property
    def key_mode(self) -> str:
        """The mode as the run key records it (``interval_aware(ε[,run])`` for an
        interval-aware cell)."""
        if self.interval_budget is None:
            return self.mode
        basis = "" if self.interval_basis == "plan" else f",{self.interval_basis}"
        return f"interval_aware({self.interval_budget:g}{basis})"

    def settings(self, base: ControllerSettings) -> ControllerSettings:
        """``base`` with this cell's ``K``, ``T_max``, ``robust_first_step`` and interval
        budget (``interval_aware`` off when the cell has none)."""
        if self.interval_budget is None:
            return replace(base, K=self.K, T_max=self.T_max,
                           robust_first_step=self.robust_first_step, interval_aware=False)
        return replace(base, K=self.K, T_max=self.T_max,
                       robust_first_step=self.robust_first_step, interval_aware=True,
                       interval_budget=self.interval_budget,
                       interval_budget_basis=self.interval_basis)

    @property
    def needs_feasible_sets(self) -> bool:
        """Whether the controller of this cell uses the robust feasible sets."""
        return self.mode == "self_triggered" or self.robust_first_step


@dataclass(frozen=True)
class Sweep:
    """The runs of a sweep: every cell of ``cells`` with every seed of ``seeds``."""

    cells: tuple[Cell, ...]
    seeds: tuple[int, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "cells", tuple(dict.fromkeys(self.cells)))
        object.__setattr__(self, "seeds", tuple(dict.fromkeys(int(s) for s in self.seeds)))

    @classmethod
    def grid(cls, K: Iterable[float], T_max: Iterable[int], seeds: Iterable[int], *,
             modes: Iterable[str] = ("self_triggered",),
             robust_first_step: Iterable[bool] = (True,),
             disturbances: Iterable[str] = ("uniform",)) -> Sweep:
        """The full product ``modes × robust_first_step × disturbances × T_max × K``."""
        cells = tuple(
            Cell(k, tm, mode, robust, dist)
            for mode, robust, dist, tm, k in itertools.product(
                tuple(modes), tuple(robust_first_step), tuple(disturbances), tuple(T_max),
                tuple(K))
        )
        return cls(cells, tuple(seeds))

    def __len__(self) -> int:
        return len(self.cells) * len(self.seeds)


def interval_aware_sweep(sweep: Sweep, budgets: Iterable[float], basis: str = "plan") -> Sweep:
    """``sweep`` with every self-triggered cell with the robust first step replaced by one
    interval-aware cell per budget (DESIGN.md §3.10); the other cells unchanged."""
    cells = []
    for cell in sweep.cells:
        if cell.mode == "self_triggered" and cell.robust_first_step:
            cells.extend(replace(cell, interval_budget=float(b), interval_basis=basis)
                         for b in budgets)
        else:
            cells.append(cell)
    return Sweep(tuple(cells), sweep.seeds)


def config_hash(scenario: Scenario) -> str:
    """First 16 hex digits of a SHA-256 of everything a run depends on besides its key:
    :meth:`Scenario.model_hash` (dynamics, sets, task, horizon), ``x0``, the cost
    (:func:`~stmpc.problem.cost.cost_key`: a cost without state terms keeps its older key)
    and the solver settings (``solver``, ``time_limit``, ``gap``)."""
    c = scenario.controller
    payload = {
        "model": scenario.model_hash(),
        "x0": np.asarray(scenario.x0, dtype=float).tolist(),
        "cost": cost_key(scenario.cost),
        "solver": [c.solver, c.time_limit, c.gap],
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def run_key(scenario_name: str, chash: str, cell: Cell, seed: int) -> RunKey:
    """The resume key of one run (in the order of ``results_db.KEY_COLUMNS``)."""
    return (scenario_name, chash, cell.key_mode, cell.robust_first_step, cell.disturbance,
            cell.K, cell.T_max, int(seed))


# --------------------------------------------------------------------------- results
