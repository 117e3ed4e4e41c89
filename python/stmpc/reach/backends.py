"""Choosing a set backend by name (``"python"`` by default, ``"julia"`` when installed)."""

from __future__ import annotations

import numpy as np

from stmpc.errors import StmpcError
from stmpc.geometry.polytope import HPolytope
from stmpc.problem.enums import BACKENDS
from stmpc.reach.backend import SetBackend


def make_backend(name: str, A: np.ndarray, B: np.ndarray, W: HPolytope) -> SetBackend:
    """A :class:`~stmpc.reach.backend.SetBackend` named ``name`` for ``x⁺ = A x + B u + w``.

    The Julia backend is imported only when asked for; it fails fast, with instructions, when
    Julia or its packages cannot be had.
    """
    if name == "python":
        from stmpc.reach.python_backend import PythonBackend

        return PythonBackend(A, B, W)
    if name == "julia":
        try:
            from stmpc.reach.julia_backend import JuliaBackend
        except ImportError as exc:  # the adapter module itself is missing
            raise StmpcError(f"the Julia backend is not available: {exc}") from exc
        return JuliaBackend(A, B, W)
    raise StmpcError(f"unknown set backend {name!r}; choose one of {', '.join(BACKENDS)}")
