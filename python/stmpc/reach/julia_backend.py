"""The Julia set backend: the STMPCReach package (LazySets.jl) called through juliacall.

This is the only module that imports :mod:`juliacall`, and it does so only when a
:class:`JuliaBackend` is created (DESIGN.md §5). Importing it is cheap and has no side effect.

Starting Julia can mean downloading it and its packages, so nothing is started before
:func:`preflight` has checked, without importing juliacall, that everything needed is there:

* the Python package ``juliacall`` (``pip install -e ".[julia]"``);
* a Julia executable: ``PYTHON_JULIACALL_EXE`` (together with ``PYTHON_JULIACALL_PROJECT``, an
  environment that has the packages, e.g. the repository's ``Project.toml``), else
  ``PYTHON_JULIAPKG_EXE``, else ``julia`` on the ``PATH`` (juliaup installs one), else the copy
  juliapkg installed earlier;
* the Julia source of STMPCReach (``julia/STMPCReach`` of a source checkout, or the file named
  by ``STMPC_JULIA_SOURCE``).

Anything missing raises :class:`~stmpc.errors.StmpcError` at once, saying what and how to get
it. Unless ``STMPC_JULIA_ALLOW_INSTALL=1`` is set, ``PYTHON_JULIAPKG_OFFLINE=yes`` is set
before juliacall is imported, so that juliapkg neither downloads Julia nor installs packages;
with it, juliapkg provisions Julia and the packages listed in ``stmpc/juliapkg.json``.

Sets cross the language boundary as NumPy arrays (``(A, b)`` of ``{x : A x ≤ b}``; lists of
polytopes row-stacked with a vector of row counts) and come back as arrays and ``bool`` s; the
operations, their algorithms and their approximation directions are documented with the Julia
functions in ``julia/STMPCReach/src``.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from stmpc.errors import SolverError, StmpcError
from stmpc.geometry.polytope import HPolytope

ALLOW_INSTALL = "STMPC_JULIA_ALLOW_INSTALL"
SOURCE = "STMPC_JULIA_SOURCE"

JULIA_PACKAGES = ("LazySets", "Polyhedra", "CDDLib", "JuMP", "HiGHS")

_REPOSITORY_SOURCE = (
    Path(__file__).resolve().parents[3] / "julia" / "STMPCReach" / "src" / "STMPCReach.jl"
)

_INSTALL_JULIA = (
    "Install Julia ≥ 1.10.3 (e.g. with juliaup: `curl -fsSL https://install.julialang.org | sh`, "
    "which puts `julia` on the PATH), or set PYTHON_JULIACALL_EXE to a Julia executable "
    "together with PYTHON_JULIACALL_PROJECT to a Julia environment that has "
    f"{', '.join(JULIA_PACKAGES)} and PythonCall (the repository's Project.toml: "
    "`julia --project=. -e 'using Pkg; Pkg.instantiate()'`), or set "
    f"{ALLOW_INSTALL}=1 to let juliacall download Julia and the packages itself."
)

_INSTALL_PACKAGES = (
    f"Run once with {ALLOW_INSTALL}=1 so that juliapkg installs PythonCall and "
    f"{', '.join(JULIA_PACKAGES)} (listed in stmpc/juliapkg.json), or point "
    "PYTHON_JULIACALL_PROJECT (with PYTHON_JULIACALL_EXE) at an environment that has them."
)

_module = None  # the loaded STMPCReach module (juliacall.ModuleValue), once started


def _truthy(value: str | None) -> bool:
    return value is not None and value.strip().lower() in {"1", "yes", "true", "on"}


def _juliapkg_julia() -> str | None:
    """The Julia that juliapkg installed into its own prefix earlier, if any.

    Reads juliapkg's state (environment variables only; no resolution, no network).
    """
    if importlib.util.find_spec("juliapkg") is None:
        return None
    try:
        from juliapkg.state import STATE
    except Exception:  # an unusual juliapkg layout: just not found
        return None
    candidate = Path(STATE.get("install", "")) / "bin" / ("julia.exe" if os.name == "nt"
                                                          else "julia")
    return str(candidate) if candidate.is_file() else None


def package_source(environ: Mapping[str, str] | None = None) -> Path:
    """The Julia file defining ``module STMPCReach``: ``STMPC_JULIA_SOURCE`` (that file, or the
    package directory holding ``src/STMPCReach.jl``), else the repository's copy."""
    environ = os.environ if environ is None else environ
    given = environ.get(SOURCE)
    if given:
        path = Path(given)
        if path.is_dir():
            path = path / "src" / "STMPCReach.jl"
        if not path.is_file():
            raise StmpcError(f"{SOURCE}={given!r}: no STMPCReach.jl there")
        return path
    if not _REPOSITORY_SOURCE.is_file():
        raise StmpcError(
            "the Julia backend loads the Julia package STMPCReach from a source checkout "
            f"(julia/STMPCReach), not found at {_REPOSITORY_SOURCE.parents[1]}; install stmpc "
            f"from the repository (`pip install -e \".[julia]\"`) or set {SOURCE} to the "
            "package directory"
        )
    return _REPOSITORY_SOURCE


def locate_julia(environ: Mapping[str, str],
                 which: Callable[[str], str | None] = shutil.which,
                 installed: Callable[[], str | None] = _juliapkg_julia) -> str | None:
    """The Julia executable juliacall would start, or ``None``; never starts anything.

    Order: ``PYTHON_JULIACALL_EXE``, ``PYTHON_JULIAPKG_EXE``, ``julia`` on the ``PATH``, then
    juliapkg's own earlier install (``installed``). A configured name that does not resolve is
    an error.
    """
    for key in ("PYTHON_JULIACALL_EXE", "PYTHON_JULIAPKG_EXE"):
        value = environ.get(key)
        if value:
            found = which(value)
            if found is None:
                raise StmpcError(f"{key}={value!r} is not an executable. {_INSTALL_JULIA}")
            return found
    return which("julia") or installed()


def preflight(environ: Mapping[str, str] | None = None, *,
              which: Callable[[str], str | None] = shutil.which,
              find_spec: Callable[[str], object] = importlib.util.find_spec,
              installed: Callable[[], str | None] = _juliapkg_julia) -> dict[str, str]:
    """Check that the Julia backend can start, without importing juliacall or starting Julia.

    Returns the environment variables to set before juliacall is imported
    (``PYTHON_JULIAPKG_OFFLINE=yes`` unless ``STMPC_JULIA_ALLOW_INSTALL`` allows downloads and
    the variable is not set already). Raises :class:`~stmpc.errors.StmpcError`, naming what is
    missing and how to install it, when juliacall, Julia or the STMPCReach source is missing.
    """
    environ = os.environ if environ is None else environ
    allow = _truthy(environ.get(ALLOW_INSTALL))
    if find_spec("juliacall") is None:
        raise StmpcError(
            "the Julia backend needs the Python package juliacall, which is not installed: "
            f"`pip install -e \".[julia]\"` (or `pip install juliacall`). {_INSTALL_JULIA}"
        )
    exe, project = environ.get("PYTHON_JULIACALL_EXE"), environ.get("PYTHON_JULIACALL_PROJECT")
    if bool(exe) != bool(project):
        raise StmpcError(
            "juliacall needs PYTHON_JULIACALL_EXE and PYTHON_JULIACALL_PROJECT set together "
            f"(only {'PYTHON_JULIACALL_EXE' if exe else 'PYTHON_JULIACALL_PROJECT'} is set)"
        )
    if project and not Path(project).exists():
        raise StmpcError(f"PYTHON_JULIACALL_PROJECT={project!r} does not exist")
    if locate_julia(environ, which, installed) is None and not allow:
        raise StmpcError(f"the Julia backend needs Julia, and no Julia executable was found. "
                         f"{_INSTALL_JULIA}")
    package_source(environ)
    changes: dict[str, str] = {}
    if not allow and "PYTHON_JULIAPKG_OFFLINE" not in environ:
        changes["PYTHON_JULIAPKG_OFFLINE"] = "yes"
    return changes


def load_julia_module():
    """Start Julia (once per process) and load STMPCReach; returns the Julia module.

    Raises :class:`~stmpc.errors.StmpcError` with instructions when anything is missing.
    """
    global _module
    if _module is not None:
        return _module
    os.environ.update(preflight())
    source = package_source()
    try:
        from juliacall import Main as jl
    except Exception as exc:  # juliacall raises plain Exceptions when Julia cannot start
        raise StmpcError(
            f"juliacall could not start Julia ({exc}). If Julia is installed but PythonCall or "
            f"the packages are not: {_INSTALL_PACKAGES} Otherwise: {_INSTALL_JULIA}"
        ) from exc
    try:
        jl.seval("import " + ", ".join(JULIA_PACKAGES))
    except Exception as exc:
        raise StmpcError(f"Julia started but cannot load its packages ({exc}). "
                         f"{_INSTALL_PACKAGES}") from exc
    try:
        _module = jl.include(str(source))
    except Exception as exc:
        raise StmpcError(f"the Julia package STMPCReach ({source}) failed to load: {exc}") \
            from exc
    return _module


class _JuliaFunctions:
    """The functions of the loaded module; a Julia exception (``juliacall.JuliaError``) in one
    of them is re-raised as :class:`~stmpc.errors.SolverError` naming the function."""

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name: str):
        function = getattr(self._module, name)

        def call(*args):
            try:
                return function(*args)
            except Exception as exc:  # juliacall.JuliaError; juliacall is not imported here
                raise SolverError(f"STMPCReach.{name} failed in Julia: {exc}") from exc

        return call


# ----------------------------------------------------------------- arrays across the boundary
def _matrix(A: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(A, dtype=float)


def _vector(b: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(b, dtype=float).reshape(-1))


def _stacked(polytopes: Sequence[HPolytope], n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row-stacked ``(A_all, b_all, counts)`` of a list of polytopes in ``n`` dimensions."""
    if not polytopes:
        return np.zeros((0, n)), np.zeros(0), np.zeros(0, dtype=np.int64)
    A = np.vstack([p.A.reshape(-1, n) for p in polytopes])
    b = np.concatenate([p.b for p in polytopes])
    counts = np.array([p.n_constraints for p in polytopes], dtype=np.int64)
    return _matrix(A), _vector(b), counts


def _polytope(A, b, n: int) -> HPolytope:
    """An :class:`HPolytope` from the Julia arrays ``A`` ``(m, n)`` and ``b`` ``(m,)``."""
    return HPolytope(np.array(A, dtype=float).reshape(-1, n), np.array(b, dtype=float))


class JuliaBackend:
    """:class:`~stmpc.reach.backend.SetBackend` on LazySets.jl (``julia/STMPCReach``).

    Same contract and tolerances as :class:`~stmpc.reach.python_backend.PythonBackend`:
    ``step`` is exact (``linear_map``, ``translate`` and ``minkowski_sum`` of LazySets),
    ``has_interior`` is a Chebyshev radius above ``tol`` (``True`` on a solver failure),
    ``is_covered`` is the region-difference cover test (``False`` on doubt) and ``contains``
    uses the absolute tolerance ``1e-7``.
    """

    name = "julia"

    def __init__(self, A: np.ndarray, B: np.ndarray, W: HPolytope, tol: float = 1e-9):
        self.A = np.asarray(A, dtype=float)
        self.B = np.asarray(B, dtype=float)
        self.W = W
        self.tol = tol
        self._jl = _JuliaFunctions(load_julia_module())

    def step(self, piece: HPolytope, u: np.ndarray) -> HPolytope:
        """``A P ⊕ {B u} ⊕ W`` (exact)."""
        shift = self.B @ np.asarray(u, dtype=float).reshape(-1)
        A, b = self._jl.step_hrep(_matrix(piece.A), _vector(piece.b), _matrix(self.A),
                                  _vector(shift), _matrix(self.W.A), _vector(self.W.b))
        return _polytope(A, b, piece.dim)

    def split(self, piece: HPolytope, cells: Sequence[HPolytope]) -> list[HPolytope | None]:
        """``P ∩ C_k`` for each cell, ``None`` where it has no interior."""
        n = piece.dim
        A_cells, b_cells, counts = _stacked(cells, n)
        A, b, sizes, kept = self._jl.split_hrep(_matrix(piece.A), _vector(piece.b), A_cells,
                                                b_cells, counts, float(self.tol))
        A = np.array(A, dtype=float).reshape(-1, n)
        b = np.array(b, dtype=float).reshape(-1)
        sizes = np.array(sizes, dtype=np.int64).reshape(-1)
        kept = np.array(kept, dtype=bool).reshape(-1)
        if sizes.size != len(cells) or kept.size != len(cells):
            raise SolverError(f"split_hrep returned {kept.size} parts for {len(cells)} cells")
        out: list[HPolytope | None] = []
        start = 0
        for size, keep in zip(sizes, kept, strict=True):
            if keep:
                out.append(HPolytope(A[start:start + size], b[start:start + size]))
                start += int(size)
            else:
                out.append(None)
        return out

    def has_interior(self, piece: HPolytope) -> bool:
        """Chebyshev radius of ``P`` above the tolerance."""
        return bool(self._jl.has_interior_hrep(_matrix(piece.A), _vector(piece.b),
                                               float(self.tol)))

    def is_empty(self, piece: HPolytope) -> bool:
        """``P = ∅`` (LazySets' ``isempty``, a feasibility LP)."""
        return bool(self._jl.is_empty_hrep(_matrix(piece.A), _vector(piece.b)))

    def is_covered(self, piece: HPolytope, members: Sequence[HPolytope]) -> bool:
        """Region-difference cover test against the union of ``members``."""
        A_members, b_members, counts = _stacked(members, piece.dim)
        return bool(self._jl.is_covered_hrep(_matrix(piece.A), _vector(piece.b), A_members,
                                             b_members, counts, float(self.tol)))

    def intersection(self, first: HPolytope, second: HPolytope) -> HPolytope:
        """Stacked inequalities of both."""
        A, b = self._jl.intersection_hrep(_matrix(first.A), _vector(first.b),
                                          _matrix(second.A), _vector(second.b))
        return _polytope(A, b, first.dim)

    def contains(self, piece: HPolytope, x: np.ndarray) -> bool:
        """``A x ≤ b + 1e-7`` (observations carry floating-point error)."""
        return bool(self._jl.contains_hrep(_matrix(piece.A), _vector(piece.b), _vector(x),
                                           1e-7))
