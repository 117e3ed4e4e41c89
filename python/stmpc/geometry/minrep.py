"""DAQP's minimal-representation routine, the geometry's one use of DAQP (imported lazily).

``daqp.minrep(A, b)`` (DAQP's Python interface, ``daqp >= 0.11``) marks the rows of
``{x : A x ≤ b}`` it finds redundant (1) and keeps the others (0), with DAQP's own dense
active-set machinery in C: ~60× faster than Clarkson's algorithm on HiGHS (one LP per row and
per facet) on the coupled chain's polytopes (``docs/DESIGN.md`` §5a). It is a *proposal*
here: :func:`stmpc.geometry.redundancy.nonredundant_rows` drops a proposed row only when its
maximum over the kept rows is certified below its offset (the same tolerance-aware
certificate as Clarkson's algorithm, by weak duality or a HiGHS LP), so a wrong proposal can
only keep a row, never enlarge a set.
"""

from __future__ import annotations

import numpy as np


def proposed_redundant(A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Boolean ``(m,)``: the rows of ``{A x ≤ b}`` (``A`` ``(m, n)``) that DAQP marks redundant,
    or ``None`` when DAQP is unavailable or its answer is malformed (callers then run
    Clarkson's algorithm)."""
    try:
        import daqp
    except ImportError:  # pragma: no cover - daqp is a dependency
        return None
    A = np.ascontiguousarray(A, dtype=float)
    b = np.ascontiguousarray(b, dtype=float).reshape(-1)
    if A.ndim != 2 or A.shape[0] != b.shape[0] or A.shape[0] == 0:
        return None
    try:
        marks = np.asarray(daqp.minrep(A, b))
    except Exception:  # noqa: BLE001 - any failure inside DAQP: the LP route instead
        return None
    if marks.shape != b.shape or not np.all((marks == 0) | (marks == 1)):
        return None
    return marks.astype(bool)
