"""The Julia set backend (DESIGN.md §5): fast failure and lazy import here, and cross-language
agreement with the Python backend where Julia is available.

The first part runs everywhere: asking for the Julia backend without Julia fails at once with
instructions and without importing juliacall, and neither ``import stmpc`` nor the Python
backend imports it. The second part (marker ``julia``) compares the two backends as sets — by
support functions in the facet normals of both results, i.e. mutual containment, to 1e-7 — on
random inputs, on the drone and planar scenarios (beliefs, safety, determinacy, refinement,
trigger times) and on one closed-loop run. It is skipped, with the reason, when juliacall or
Julia is missing; in this project's CI it has never run, because Julia cannot be installed.
"""

from __future__ import annotations

import inspect
import os
import subprocess
import sys

import numpy as np
import pytest

from stmpc.errors import StmpcError
from stmpc.geometry import ops
from stmpc.geometry.lp import maximize_many
from stmpc.geometry.polytope import HPolytope
from stmpc.reach import julia_backend
from stmpc.reach.backend import SetBackend
from stmpc.reach.backends import make_backend
from stmpc.reach.python_backend import PythonBackend


def _unavailable() -> str | None:
    """Why the Julia backend cannot start here (``None`` when it can): the first sentence of
    the preflight error."""
    try:
        julia_backend.preflight()
    except StmpcError as exc:
        return str(exc).split(". ")[0]
    return None


JULIA_MISSING = _unavailable()
needs_julia = [pytest.mark.julia,
               pytest.mark.skipif(JULIA_MISSING is not None,
                                  reason=f"Julia backend unavailable: {JULIA_MISSING}")]


# ================================================================= runs everywhere
def _run_python(code: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=120, check=False)


def _clean_env(tmp_path) -> dict[str, str]:
    """The current environment without any Julia configuration and without ``julia`` on the
    PATH (only the directory of this Python)."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON_JULIACALL_", "PYTHON_JULIAPKG_", "STMPC_JULIA_",
                                "JULIA_"))}
    env["PATH"] = os.path.dirname(sys.executable)
    env["PYTHON_JULIAPKG_PROJECT"] = str(tmp_path / "julia_env")  # no earlier juliapkg install
    env["JULIA_DEPOT_PATH"] = str(tmp_path / "depot")
    return env


def test_import_stmpc_and_the_python_backend_never_import_juliacall(tmp_path):
    code = (
        "import sys\n"
        "import numpy as np\n"
        "import stmpc\n"
        "from stmpc.geometry.polytope import HPolytope\n"
        "from stmpc.reach.backends import make_backend\n"
        "import stmpc.reach.julia_backend\n"
        "W = HPolytope.box(-0.05 * np.ones(2), 0.05 * np.ones(2))\n"
        "backend = make_backend('python', np.eye(2), np.ones((2, 1)), W)\n"
        "P = backend.step(HPolytope.box(np.zeros(2), np.ones(2)), np.array([1.0]))\n"
        "assert backend.name == 'python' and backend.has_interior(P)\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('juliacall', 'juliapkg')))\n"
    )
    result = _run_python(code, _clean_env(tmp_path))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_asking_for_the_julia_backend_without_julia_fails_fast_with_instructions(tmp_path):
    code = (
        "import sys\n"
        "import numpy as np\n"
        "from stmpc.errors import StmpcError\n"
        "from stmpc.geometry.polytope import HPolytope\n"
        "from stmpc.reach.backends import make_backend\n"
        "W = HPolytope.box(-0.05 * np.ones(2), 0.05 * np.ones(2))\n"
        "try:\n"
        "    make_backend('julia', np.eye(2), np.ones((2, 1)), W)\n"
        "except StmpcError as exc:\n"
        "    print('juliacall' in sys.modules)\n"
        "    print(exc)\n"
        "else:\n"
        "    print('no error')\n"
    )
    # the timeout turns a hang (e.g. a download attempt) into a failure
    result = _run_python(code, _clean_env(tmp_path))
    assert result.returncode == 0, result.stderr
    first, _, message = result.stdout.partition("\n")
    assert first == "False"
    # what is missing and every way to get it
    assert "juliacall" in message or "no Julia executable" in message
    for hint in ("juliaup", "PYTHON_JULIACALL_EXE", "PYTHON_JULIACALL_PROJECT",
                 "STMPC_JULIA_ALLOW_INSTALL=1"):
        assert hint in message
    assert not (tmp_path / "julia_env").exists()  # juliapkg was never asked to resolve


def _spec(found: bool):
    return lambda name: object() if found else None


def _which(table: dict[str, str]):
    return lambda name: table.get(name)


def test_preflight_without_juliacall_says_how_to_install_it():
    with pytest.raises(StmpcError, match=r'pip install -e "\.\[julia\]"'):
        julia_backend.preflight({}, which=_which({"julia": "/usr/bin/julia"}),
                                find_spec=_spec(False), installed=lambda: None)


def test_preflight_without_julia_says_how_to_install_it():
    with pytest.raises(StmpcError, match="no Julia executable was found") as info:
        julia_backend.preflight({}, which=_which({}), find_spec=_spec(True),
                                installed=lambda: None)
    assert "juliaup" in str(info.value) and "STMPC_JULIA_ALLOW_INSTALL=1" in str(info.value)


def test_preflight_goes_offline_unless_downloads_are_allowed(tmp_path):
    found = {"julia": "/usr/bin/julia"}
    assert julia_backend.preflight({}, which=_which(found), find_spec=_spec(True),
                                   installed=lambda: None) == {"PYTHON_JULIAPKG_OFFLINE": "yes"}
    # the user's own setting is respected
    assert julia_backend.preflight({"PYTHON_JULIAPKG_OFFLINE": "no"}, which=_which(found),
                                   find_spec=_spec(True), installed=lambda: None) == {}
    # allowed: no Julia needed yet (juliacall will install it), nothing forced offline
    assert julia_backend.preflight({"STMPC_JULIA_ALLOW_INSTALL": "1"}, which=_which({}),
                                   find_spec=_spec(True), installed=lambda: None) == {}
    # a Julia installed earlier by juliapkg counts
    assert julia_backend.preflight({}, which=_which({}), find_spec=_spec(True),
                                   installed=lambda: "/x/bin/julia") == {
        "PYTHON_JULIAPKG_OFFLINE": "yes"}


def test_preflight_checks_the_juliacall_variables():
    ok = {"find_spec": _spec(True), "installed": lambda: None}
    with pytest.raises(StmpcError, match="set together"):
        julia_backend.preflight({"PYTHON_JULIACALL_EXE": "julia"},
                                which=_which({"julia": "/usr/bin/julia"}), **ok)
    with pytest.raises(StmpcError, match="is not an executable"):
        julia_backend.preflight({"PYTHON_JULIACALL_EXE": "/nowhere/julia",
                                 "PYTHON_JULIACALL_PROJECT": "/"}, which=_which({}), **ok)
    with pytest.raises(StmpcError, match="does not exist"):
        julia_backend.preflight({"PYTHON_JULIACALL_EXE": "julia",
                                 "PYTHON_JULIACALL_PROJECT": "/nowhere/at/all"},
                                which=_which({"julia": "/usr/bin/julia"}), **ok)
    with pytest.raises(StmpcError, match="is not an executable"):
        julia_backend.preflight({"PYTHON_JULIAPKG_EXE": "nojulia"}, which=_which({}), **ok)


def test_preflight_checks_the_julia_source(tmp_path):
    ok = {"which": _which({"julia": "/usr/bin/julia"}), "find_spec": _spec(True),
          "installed": lambda: None}
    with pytest.raises(StmpcError, match="no STMPCReach.jl there"):
        julia_backend.preflight({"STMPC_JULIA_SOURCE": str(tmp_path)}, **ok)
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "STMPCReach.jl").write_text("module STMPCReach end\n")
    julia_backend.preflight({"STMPC_JULIA_SOURCE": str(tmp_path)}, **ok)
    assert julia_backend.package_source({"STMPC_JULIA_SOURCE": str(tmp_path)}) == (
        tmp_path / "src" / "STMPCReach.jl")


def test_julia_backend_has_every_protocol_method_with_the_python_signatures():
    members = [name for name in dir(SetBackend) if not name.startswith("_")]
    assert {"step", "split", "has_interior", "is_empty", "is_covered", "intersection",
            "contains"} <= set(members)
    for name in members:
        if name == "name":
            continue
        ours = inspect.signature(getattr(julia_backend.JuliaBackend, name))
        theirs = inspect.signature(getattr(PythonBackend, name))
        assert list(ours.parameters) == list(theirs.parameters), name
    assert julia_backend.JuliaBackend.name == "julia"
    assert list(inspect.signature(julia_backend.JuliaBackend).parameters) == list(
        inspect.signature(PythonBackend).parameters)


def test_row_stacking_of_polytope_lists():
    P = HPolytope.box(np.zeros(2), np.ones(2))
    Q = HPolytope(np.array([[1.0, 1.0]]), np.array([1.5]))
    A, b, counts = julia_backend._stacked([P, HPolytope.whole_space(2), Q], 2)
    assert A.shape == (5, 2) and b.shape == (5,)
    assert counts.tolist() == [4, 0, 1]
    assert np.array_equal(A[4], [1.0, 1.0]) and b[4] == 1.5
    A, b, counts = julia_backend._stacked([], 3)
    assert A.shape == (0, 3) and b.shape == (0,) and counts.shape == (0,)


def test_a_julia_exception_becomes_a_solver_error(monkeypatch):
    from stmpc.errors import SolverError

    class Failing:
        def step_hrep(self, *args):
            raise RuntimeError("LoadError: boom")

    monkeypatch.setattr(julia_backend, "_module", Failing())
    W = HPolytope.box(-0.05 * np.ones(2), 0.05 * np.ones(2))
    backend = make_backend("julia", np.eye(2), np.ones((2, 1)), W)
    with pytest.raises(SolverError, match="STMPCReach.step_hrep failed in Julia: LoadError"):
        backend.step(HPolytope.box(np.zeros(2), np.ones(2)), np.array([1.0]))


# ================================================================= needs Julia
def _unit(rows: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(rows, axis=1)
    return rows[norms > 1e-12] / norms[norms > 1e-12, None]


def assert_same_set(P: HPolytope, Q: HPolytope, tol: float = 1e-7) -> None:
    """``P = Q``: equal support functions in the facet normals of both (mutual containment)."""
    assert P.dim == Q.dim
    empty_p, empty_q = ops.is_empty(P), ops.is_empty(Q)
    assert empty_p == empty_q
    if empty_p:
        return
    D = np.vstack([_unit(P.A), _unit(Q.A), np.eye(P.dim), -np.eye(P.dim)])
    hp, hq = ops.support(P, D), ops.support(Q, D)
    scale = np.maximum(1.0, np.abs(np.where(np.isfinite(hp), hp, 0.0)))
    assert np.array_equal(np.isfinite(hp), np.isfinite(hq))
    finite = np.isfinite(hp)
    assert np.all(np.abs(hp[finite] - hq[finite]) <= tol * scale[finite]), (
        f"support functions differ by {np.max(np.abs(hp[finite] - hq[finite]))}")


def _lp_support(P: HPolytope, D: np.ndarray) -> np.ndarray:
    """``h_P(d)`` for the rows of ``D`` by one LP each on the H-representation alone."""
    values, statuses = maximize_many(P.A, P.b, D)
    assert all(status == "optimal" for status in statuses), statuses
    return values


def assert_exact_step(R: HPolytope, P: HPolytope, A: np.ndarray, shift: np.ndarray,
                      W: HPolytope, rng: np.random.Generator, tol: float = 1e-7) -> None:
    """``R = A P ⊕ {shift} ⊕ W``, against the independent oracle
    ``h(d) = h_P(Aᵀd) + d·shift + h_W(d)``: equal in every facet normal of ``R`` (so the exact
    set lies in ``R``) and in 200 random directions and the axes (so ``R`` is no larger)."""
    n = P.dim
    D = np.vstack([_unit(R.A), np.eye(n), -np.eye(n), _unit(rng.normal(size=(200, n)))])
    exact = _lp_support(P, D @ A) + D @ shift + _lp_support(W, D)
    got = _lp_support(HPolytope(R.A, R.b), D)
    scale = np.maximum(1.0, np.abs(exact))
    assert np.all(np.abs(got - exact) <= tol * scale), (
        f"step differs from the exact set by {np.max(np.abs(got - exact))}")


def random_polytope(rng: np.random.Generator, n: int, cuts: int = 4) -> HPolytope:
    """A full-dimensional polytope: a random box cut by ``cuts`` half-spaces that keep its
    centre well inside."""
    centre = rng.uniform(-2.0, 2.0, n)
    half = rng.uniform(0.3, 1.5, n)
    box = HPolytope.box(centre - half, centre + half)
    normals = _unit(rng.normal(size=(cuts, n)))
    offsets = normals @ centre + rng.uniform(0.2, 0.8, len(normals)) * (np.abs(normals) @ half)
    return HPolytope(np.vstack([box.A, normals]), np.concatenate([box.b, offsets]))


class NumpyStandIn:
    """A stand-in for the Julia module STMPCReach with the same array contract, on the Python
    geometry: runs the adapter and these tests where Julia cannot (checks the adapter's
    marshalling and the tests themselves, not Julia). Like juliacall, it receives the NumPy
    arrays the adapter passes; it insists on C-contiguous float64 arrays (int64 counts)."""

    @staticmethod
    def _arrays(*arrays, counts=None):
        for a in arrays:
            assert isinstance(a, np.ndarray) and a.dtype == np.float64, type(a)
            assert a.flags.c_contiguous
        if counts is not None:
            assert isinstance(counts, np.ndarray) and counts.dtype == np.int64
            assert counts.ndim == 1

    @staticmethod
    def _blocks(A, b, counts):
        edges = np.concatenate([[0], np.cumsum(counts)])
        assert edges[-1] == len(b) == A.shape[0]
        return [HPolytope(A[i:j], b[i:j]) for i, j in zip(edges[:-1], edges[1:], strict=True)]

    def step_hrep(self, A_P, b_P, A, Bu, A_W, b_W):
        self._arrays(A_P, b_P, A, Bu, A_W, b_W)
        out = ops.minkowski_sum(ops.affine_map(HPolytope(A_P, b_P), A, Bu), HPolytope(A_W, b_W))
        return out.A.copy(), out.b.copy()

    def split_hrep(self, A_P, b_P, A_cells, b_cells, counts, tol):
        self._arrays(A_P, b_P, A_cells, b_cells, counts=counts)
        assert isinstance(tol, float)
        parts, sizes, kept = [], [], []
        for cell in self._blocks(A_cells, b_cells, counts):
            part = HPolytope(A_P, b_P).intersect(cell)
            keep = ops.has_interior(part, tol)
            kept.append(keep)
            sizes.append(part.n_constraints if keep else 0)
            if keep:
                parts.append(part)
        n = A_P.shape[1]
        A = np.vstack([p.A for p in parts]) if parts else np.zeros((0, n))
        b = np.concatenate([p.b for p in parts]) if parts else np.zeros(0)
        return A, b, np.array(sizes), np.array(kept)

    def has_interior_hrep(self, A, b, tol):
        self._arrays(A, b)
        return ops.has_interior(HPolytope(A, b), tol)

    def is_empty_hrep(self, A, b):
        self._arrays(A, b)
        return ops.is_empty(HPolytope(A, b))

    def is_covered_hrep(self, A_P, b_P, A_members, b_members, counts, tol):
        from stmpc.geometry import cover

        self._arrays(A_P, b_P, A_members, b_members, counts=counts)
        return cover.is_covered(HPolytope(A_P, b_P), self._blocks(A_members, b_members, counts),
                                tol=tol)

    def intersection_hrep(self, A_P, b_P, A_Q, b_Q):
        self._arrays(A_P, b_P, A_Q, b_Q)
        return np.vstack([A_P, A_Q]), np.concatenate([b_P, b_Q])

    def contains_hrep(self, A, b, x, tol):
        self._arrays(A, b, x)
        return bool(np.all(A @ x <= b + tol))


@pytest.fixture(scope="module", params=[pytest.param("julia", marks=needs_julia), "stand-in"])
def engine(request):
    """What ``make_backend("julia", …)`` runs on: Julia (started once; skipped when missing)
    or the NumPy stand-in (always)."""
    if request.param == "julia":
        julia_backend.load_julia_module()
        yield "julia"
        return
    saved = julia_backend._module
    julia_backend._module = NumpyStandIn()
    try:
        yield "stand-in"
    finally:
        julia_backend._module = saved


def _pair(A, B, W):
    return make_backend("python", A, B, W), make_backend("julia", A, B, W)


@pytest.mark.usefixtures("engine")
class TestAgainstThePythonBackend:
    """Both backends give the same sets and the same answers (the Python one is the oracle)."""

    @pytest.mark.parametrize("n", [2, 3, 4])
    def test_step_is_the_exact_set(self, n):
        rng = np.random.default_rng(100 + n)
        m = 2 if n > 2 else 1
        W = HPolytope.box(-rng.uniform(0.01, 0.1, n), rng.uniform(0.01, 0.1, n))
        for _ in range(5):
            A = rng.normal(size=(n, n))
            B = rng.normal(size=(n, m))
            py, jl = _pair(A, B, W)
            P = random_polytope(rng, n)
            u = rng.uniform(-1.0, 1.0, m)
            result = jl.step(P, u)
            assert_exact_step(result, P, A, B @ u, W, rng)
            assert_same_set(result, py.step(P, u))

    def test_step_with_a_singular_map(self):
        rng = np.random.default_rng(7)
        A = np.array([[1.0, 1.0], [0.0, 0.0]])
        W = HPolytope.box(-0.05 * np.ones(2), 0.05 * np.ones(2))
        py, jl = _pair(A, np.array([[0.5], [1.0]]), W)
        P = random_polytope(rng, 2)
        assert_same_set(jl.step(P, np.array([0.3])), py.step(P, np.array([0.3])))

    def test_zero_rows_are_trivial_or_empty_in_every_operation(self):
        # 0·x ≤ c holds everywhere for c ≥ 0 and nowhere for c < 0; LazySets cannot hold such
        # a row, so the Julia side must drop it or read the set as empty, as Python does
        rng = np.random.default_rng(8)
        n = 2
        W = HPolytope.box(-0.05 * np.ones(n), 0.05 * np.ones(n))
        py, jl = _pair(np.array([[1.0, 0.5], [0.0, 1.0]]), np.array([[0.5], [1.0]]), W)
        u = np.array([0.4])
        P = random_polytope(rng, n)

        def with_row(Q, c):
            return HPolytope(np.vstack([Q.A, np.zeros((1, n))]), np.append(Q.b, c))

        trivial, impossible = with_row(P, 0.5), with_row(P, -0.5)
        assert not jl.is_empty(trivial) and jl.is_empty(impossible)
        assert jl.has_interior(trivial) and not jl.has_interior(impossible)
        assert_same_set(jl.step(trivial, u), py.step(P, u))
        assert jl.is_empty(jl.step(impossible, u))
        centre = ops.chebyshev_ball(P)[0]
        halves = [HPolytope(np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([centre[0], 1.0])),
                  HPolytope(np.array([[-1.0, 0.0]]), np.array([-centre[0]])),
                  with_row(HPolytope.whole_space(n), -1.0)]
        # the cells: both sides of x₁ = centre₁ (one with a trivial zero row), and an empty one
        parts_jl, parts_py = jl.split(trivial, halves), py.split(trivial, halves)
        dropped = [p is None for p in parts_jl]
        assert dropped == [p is None for p in parts_py] == [False, False, True]
        for mine, theirs in zip(parts_jl[:2], parts_py[:2], strict=True):
            assert_same_set(mine, theirs)
        assert all(jl.split(impossible, halves)[k] is None for k in range(3))
        for members, expected in ((halves[:2], True), (halves[1:], False),
                                  ([with_row(P, -1.0)], False), ([with_row(P, 1.0)], True)):
            assert jl.is_covered(trivial, members) == py.is_covered(trivial, members) == expected
        assert jl.is_covered(impossible, []) and py.is_covered(impossible, [])
        point = with_row(HPolytope.box(centre, centre), 2.0)
        assert jl.is_covered(point, [with_row(P, 0.0)]) == py.is_covered(point, [P]) is True

    @pytest.mark.parametrize("n", [2, 4])
    def test_split_keeps_the_same_parts(self, n):
        rng = np.random.default_rng(200 + n)
        W = HPolytope.box(-0.05 * np.ones(n), 0.05 * np.ones(n))
        py, jl = _pair(np.eye(n), np.eye(n)[:, :1], W)
        for _ in range(5):
            P = random_polytope(rng, n)
            inner = rng.uniform(-0.2, 0.2, n) + ops.chebyshev_ball(P)[0]
            a = _unit(rng.normal(size=(1, n)))[0]
            far = a @ inner + 100.0
            cells = [HPolytope(a[None, :], np.array([a @ inner])),       # one side
                     HPolytope(-a[None, :], np.array([-(a @ inner)])),   # the other side
                     HPolytope(-a[None, :], np.array([-far])),           # misses P
                     HPolytope.whole_space(n),                           # keeps P
                     random_polytope(rng, n)]
            parts_py, parts_jl = py.split(P, cells), jl.split(P, cells)
            assert [p is None for p in parts_jl] == [p is None for p in parts_py]
            assert parts_jl[2] is None and parts_jl[3] is not None
            for mine, theirs in zip(parts_jl, parts_py, strict=True):
                if theirs is not None:
                    assert_same_set(mine, theirs)

    def test_interior_emptiness_containment_and_intersection_agree(self):
        rng = np.random.default_rng(300)
        n = 3
        W = HPolytope.box(-0.05 * np.ones(n), 0.05 * np.ones(n))
        py, jl = _pair(np.eye(n), np.eye(n)[:, :1], W)
        flat = HPolytope.box(np.array([0.0, 0.0, 0.5]), np.array([1.0, 1.0, 0.5]))
        assert not jl.has_interior(flat) and not jl.is_empty(flat)
        assert jl.is_empty(HPolytope.empty(n)) and not jl.has_interior(HPolytope.empty(n))
        for _ in range(20):
            P, Q = random_polytope(rng, n), random_polytope(rng, n)
            both_jl, both_py = jl.intersection(P, Q), py.intersection(P, Q)
            assert_same_set(both_jl, both_py)
            assert jl.has_interior(both_jl) == py.has_interior(both_py)
            assert jl.is_empty(both_jl) == py.is_empty(both_py)
            points = rng.uniform(-4.0, 4.0, size=(50, n))
            slack = np.max(points @ P.A.T - P.b, axis=1)
            for x in points[np.abs(slack) > 1e-6]:
                assert jl.contains(P, x) == py.contains(P, x)

    def test_cover_agrees_on_covered_and_uncovered_pieces(self):
        rng = np.random.default_rng(400)
        n = 2
        W = HPolytope.box(-0.05 * np.ones(n), 0.05 * np.ones(n))
        py, jl = _pair(np.eye(n), np.eye(n)[:, :1], W)
        for _ in range(10):
            lower, upper = rng.uniform(-1.0, 0.0, n), rng.uniform(1.0, 2.0, n)
            P = HPolytope.box(lower, upper)
            cut = rng.uniform(0.2, 0.8)
            mid = lower[0] + cut * (upper[0] - lower[0])
            overlap = rng.uniform(0.0, 0.1)
            left = HPolytope.box(lower - 0.1, np.array([mid + overlap, upper[1] + 0.1]))
            right = HPolytope.box(np.array([mid - overlap, lower[1] - 0.1]), upper + 0.1)
            gap = HPolytope.box(np.array([mid + 0.01, lower[1] - 0.1]), upper + 0.1)
            extra = random_polytope(rng, n)
            for members, expected in (([left, right], True), ([right, extra, left], True),
                                      ([left, gap], None), ([left], False), ([], False)):
                answer = jl.is_covered(P, members)
                assert answer == py.is_covered(P, members)
                if expected is not None:
                    assert answer == expected


@pytest.fixture(scope="module")
def feasible_sets(tmp_path_factory):
    """``scenario -> FeasibleSets``, computed once per scenario into a temporary cache."""
    from stmpc.io.cache import load_or_compute

    cache = tmp_path_factory.mktemp("feasible")
    return lambda scenario: load_or_compute(scenario, cache)


def _compare_predictions(scenario, sets, t_s, x, inputs, seed, refinements=20):
    """Beliefs, safety, determinacy and refinement along ``inputs`` with both backends."""
    from stmpc.control.plant import sample_disturbances
    from stmpc.reach.belief import Piece, predict, refine
    from stmpc.reach.task_geometry import TaskGeometry
    from stmpc.reach.trigger import TriggerContext, is_determinate, is_safe

    system, W, form = scenario.system, scenario.W, scenario.normal_form
    py, jl = _pair(system.A, system.B, W)
    geometry = TaskGeometry(form)
    ctx_py = TriggerContext(py, geometry, sets, system.A, system.B, W)
    ctx_jl = TriggerContext(jl, geometry, sets, system.A, system.B, W)
    rng = np.random.default_rng(seed)
    start = (Piece.observed(x, form.all_indices),)
    belief_py, belief_jl = start, start
    states = np.tile(x, (200, 1))
    for k, u in enumerate(np.asarray(inputs, dtype=float)):
        t = t_s + k
        belief_py = predict(belief_py, t, u, py, geometry, W, system.B, system.A)
        belief_jl = predict(belief_jl, t, u, jl, geometry, W, system.B, system.A)
        assert [p.indices for p in belief_jl] == [p.indices for p in belief_py], f"step {k + 1}"
        for mine, theirs in zip(belief_jl, belief_py, strict=True):
            assert_same_set(mine.polytope, theirs.polytope)
        assert is_safe(belief_py, t + 1, ctx_jl) == is_safe(belief_py, t + 1, ctx_py)
        assert is_determinate(belief_py, t + 1, ctx_jl) == is_determinate(belief_py, t + 1,
                                                                            ctx_py)
        states = (states @ system.A.T + u @ system.B.T
                  + sample_disturbances(W, "uniform", len(states), rng))
        for state in states[:refinements]:
            chosen_py, chosen_jl = refine(belief_py, state, py), refine(belief_jl, state, jl)
            index_py = next(i for i, p in enumerate(belief_py) if p is chosen_py)
            index_jl = next(i for i, p in enumerate(belief_jl) if p is chosen_jl)
            assert index_jl == index_py


@pytest.mark.usefixtures("engine")
class TestScenarios:
    """The two shipped scenarios, step by step and in closed loop."""

    def test_drone_predictions_agree(self, drone, feasible_sets):
        inputs = np.array([[2.0], [1.0], [0.5], [0.0], [-0.5], [-1.0], [-1.0], [0.0]])
        _compare_predictions(drone, feasible_sets(drone), 0, drone.x0, inputs, seed=11)

    def test_planar_predictions_agree(self, planar, feasible_sets):
        inputs = np.array([[2.0, 2.0], [2.0, 1.0], [1.0, 0.0]])
        _compare_predictions(planar, feasible_sets(planar), 0, planar.x0, inputs, seed=12,
                             refinements=5)

    @pytest.mark.parametrize("K,T_max", [(0.3, 5), (0.001, 10)])
    def test_drone_trigger_times_agree(self, drone, feasible_sets, K, T_max):
        from stmpc.planning import plan
        from stmpc.reach.task_geometry import TaskGeometry
        from stmpc.reach.trigger import TriggerContext, trigger_time

        form, system = drone.normal_form, drone.system
        sets = feasible_sets(drone)
        result = plan(drone, 0, drone.x0, form.all_indices, K)
        assert result.feasible
        taus = []
        for name in ("python", "julia"):
            backend = make_backend(name, system.A, system.B, drone.W)
            ctx = TriggerContext(backend, TaskGeometry(form), sets, system.A, system.B,
                                 drone.W)
            trig = trigger_time(0, drone.x0, form.all_indices, result.inputs, ctx, T_max,
                                form.horizon)
            taus.append((trig.tau, trig.reason, trig.unsafe_at, trig.indeterminate))
        assert taus[0] == taus[1]

    def test_one_closed_loop_run_triggers_at_the_same_instants(self, drone, feasible_sets):
        from stmpc.control.closed_loop import RunOptions, SelfTriggeredController

        sets = feasible_sets(drone)
        runs = [SelfTriggeredController(drone, backend=name, feasible_sets=sets)
                .run(RunOptions("uniform", 3)) for name in ("python", "julia")]
        assert runs[1].trigger_times == runs[0].trigger_times
        np.testing.assert_allclose(runs[1].states, runs[0].states, atol=1e-6)
