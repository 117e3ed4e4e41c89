"""What the sub-commands share: exit codes, the sub-parser factory, text and JSON helpers."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from stmpc.geometry.polytope import HPolytope

EXIT_OK = 0
EXIT_INFEASIBLE = 1
EXIT_ERROR = 2

#: Help of every SCENARIO argument.
SCENARIO_HELP = ("scenario file (TOML), or the name of a packaged scenario such as drone "
                 "('stmpc scenarios' lists them)")


def subparser(subparsers: Any, name: str, summary: str, description: str, epilog: str
               ) -> argparse.ArgumentParser:
    return subparsers.add_parser(
        name, help=summary, description=description, epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )

def set_text(poly: HPolytope, names: Sequence[str]) -> str:
    bounds = box_bounds(poly)
    if bounds is None:
        return f"polytope with {poly.n_constraints} constraints in R^{poly.dim}"
    lower, upper = bounds
    return "box " + " x ".join(
        f"[{lo:g}, {hi:g}]" for lo, hi in zip(lower, upper, strict=True)
    ) + f"  ({', '.join(names)})"


def box_bounds(poly: HPolytope) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` when ``poly`` has exactly the rows of :meth:`HPolytope.box`."""
    n = poly.dim
    if poly.A.shape != (2 * n, n) or not np.array_equal(poly.A, np.vstack([np.eye(n), -np.eye(n)])):
        return None
    return -poly.b[n:], poly.b[:n]


def cost_text(cost: Any) -> str:
    if cost.kind == "quadratic":
        text = "quadratic, sum_k u_k' R u_k" + (" (R = I)" if cost.R is None else
                                                f" (R = {np.asarray(cost.R).tolist()})")
        if cost.has_state_terms:
            r = "0" if cost.reference is None else np.asarray(cost.reference).tolist()
            text += (" + sum_k (x_k - r)' Q (x_k - r) + (x_T - r)' P (x_T - r)"
                     f" (Q = {None if cost.Q is None else np.asarray(cost.Q).tolist()}, "
                     f"P = {None if cost.terminal is None else np.asarray(cost.terminal).tolist()}"
                     f", r = {r})")
        return text
    return "l1, sum_k r . |u_k|" + ("" if cost.weights is None else
                                    f" (r = {np.asarray(cost.weights).tolist()})")


def vector_text(v: Any) -> str:
    return "[" + ", ".join(f"{x:g}" for x in np.asarray(v, dtype=float).reshape(-1)) + "]"


def number_text(value: Any) -> str:
    if value is None:
        return "-"
    value = float(value)
    return f"{value:.6f}" if math.isfinite(value) else str(value)


def json_value(value: Any) -> Any:
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return [json_value(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [json_value(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
