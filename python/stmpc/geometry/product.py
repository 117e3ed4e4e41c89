"""Product structure: polytopes and dynamics that split into independent coordinate blocks.

A polytope ``P = {x : A x ≤ b}`` whose every row involves the coordinates of one block only is
the Cartesian product ``P = P_1 × … × P_k`` of the polytopes of its blocks. Redundancy, the
vertex set (the product of the blocks' vertex sets), emptiness and the robust pre-image under
block-diagonal dynamics all decompose, so ``n/2`` stacked double integrators are handled as
``n/2`` planar problems (exact, closed forms in 2-D) instead of one ``n``-dimensional one whose
vertex count is the product of the blocks' (DESIGN.md §3.1; measured in ``docs/DESIGN.md``,
"Set representation at scale").

The blocks are the connected components of the graph on coordinates joined by a common row
(:func:`row_blocks`), and for dynamics of the graph on states and inputs joined by nonzeros of
``A`` and ``B`` and by common rows of the target and of ``U`` (:func:`dynamics_blocks`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from stmpc.geometry.polytope import HPolytope

#: Largest vertex count of a product that is attached to it as its cached vertex set.
MAX_PRODUCT_VERTICES = 4096


def _components(n_nodes: int, groups: list[np.ndarray]) -> list[np.ndarray]:
    """Connected components of the graph whose every group of nodes is a clique (union-find)."""
    parent = list(range(n_nodes))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for group in groups:
        if len(group) > 1:
            root = find(int(group[0]))
            for j in group[1:]:
                other = find(int(j))
                if other != root:
                    parent[other] = root
    roots = np.array([find(i) for i in range(n_nodes)])
    return [np.flatnonzero(roots == r) for r in dict.fromkeys(roots.tolist())]


def row_blocks(A: np.ndarray) -> list[np.ndarray]:
    """The coordinate blocks of the rows of ``A`` ``(m, n)``: index arrays partitioning
    ``0..n−1`` (a coordinate in no row is a block of its own)."""
    nz = np.abs(A) > 0.0
    return _components(A.shape[1], [np.flatnonzero(row) for row in nz])


def dynamics_blocks(A: np.ndarray, B: np.ndarray, target_rows: np.ndarray, input_rows: np.ndarray
                    ) -> list[tuple[np.ndarray, np.ndarray]]:
    """``[(states, inputs), …]``: the blocks of ``x⁺ = A x + B u`` together with the rows of a
    target set (over states) and of ``U`` (over inputs); blocks without states are left out."""
    n, m = B.shape
    groups = [np.flatnonzero(np.abs(r) > 0.0) for r in target_rows]
    groups += [n + np.flatnonzero(np.abs(r) > 0.0) for r in input_rows]
    for i in range(n):
        groups.append(np.concatenate([[i], np.flatnonzero(A[i] != 0.0),
                                      n + np.flatnonzero(B[i] != 0.0)]).astype(int))
    out = []
    for comp in _components(n + m, groups):
        states, inputs = comp[comp < n], comp[comp >= n] - n
        if len(states):
            out.append((states, inputs))
    return out


def rows_in(A: np.ndarray, block: np.ndarray) -> np.ndarray:
    """Indices of the rows of ``A`` that involve only coordinates of ``block``."""
    outside = np.ones(A.shape[1], dtype=bool)
    outside[block] = False
    return np.flatnonzero(~np.any(np.abs(A[:, outside]) > 0.0, axis=1))


def embed(parts: list[tuple[np.ndarray, HPolytope]], n: int) -> HPolytope:
    """The product ``{x : x_{block_k} ∈ P_k ∀k}`` of polytopes given on coordinate blocks.

    An empty factor makes the product empty. The vertex set is attached when every coordinate
    has a bounded factor with cached vertices and the product has at most
    :data:`MAX_PRODUCT_VERTICES` points.
    """
    rows, rhs, covered = [], [], np.zeros(n, dtype=bool)
    vertex_sets: list[tuple[np.ndarray, np.ndarray]] = []
    for block, P in parts:
        if P.vertices is not None and len(P.vertices) == 0:
            return HPolytope.empty(n)
        R = np.zeros((P.n_constraints, n))
        R[:, block] = P.A
        rows.append(R)
        rhs.append(P.b)
        covered[block] = True
        if P.vertices is not None:
            vertex_sets.append((block, P.vertices))
    A = np.vstack(rows) if rows else np.zeros((0, n))
    b = np.concatenate(rhs) if rhs else np.zeros(0)
    V = None
    count = int(np.prod([len(Vk) for _, Vk in vertex_sets])) if vertex_sets else 0
    if covered.all() and len(vertex_sets) == len(parts) and 0 < count <= MAX_PRODUCT_VERTICES:
        V = np.zeros((1, n))
        for block, Vk in vertex_sets:
            V = np.repeat(V, len(Vk), axis=0)
            V[:, block] = np.tile(Vk, (len(V) // len(Vk), 1))
    return HPolytope(A, b, vertices=V)


def reduce_blocks(A: np.ndarray, b: np.ndarray, blocks: list[np.ndarray],
                  reduce: Callable[[HPolytope], HPolytope]) -> HPolytope:
    """``reduce`` applied to each factor of the product ``{A x ≤ b}`` over ``blocks``, and the
    results put together (:func:`embed`)."""
    n = A.shape[1]
    parts = []
    for block in blocks:
        idx = rows_in(A, block)
        if len(idx) == 0:
            continue
        parts.append((block, reduce(HPolytope(A[np.ix_(idx, block)], b[idx]))))
    return embed(parts, n)
