"""The Julia backend's source, checked without Julia (DESIGN.md §5).

Julia cannot be installed on the project's machines, so the Julia package is checked here by
reading it: every Julia function the Python adapter calls must be defined in
``julia/STMPCReach/src`` *and* exported, with a method accepting the number of arguments the
adapter passes; the three package manifests must agree; and the fatou lint must be clean. The
parser is checked on a deliberately wrong snippet, so that it can fail.
"""

from __future__ import annotations

import ast
import json
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "julia" / "STMPCReach"
ADAPTER = ROOT / "python" / "stmpc" / "reach" / "julia_backend.py"
PROTOCOL_CALLS = {"step_hrep", "split_hrep", "has_interior_hrep", "is_empty_hrep",
                  "is_covered_hrep", "intersection_hrep", "contains_hrep"}
STDLIBS = {"LinearAlgebra", "Test", "Random", "SparseArrays", "Printf"}

_NAME = r"[^\W\d][\w!]*"


# ----------------------------------------------------------------- a small Julia reader
def strip_julia(source: str, keep_strings: bool = False) -> str:
    """``source`` with comments (``# …``, nested ``#= … =#``) and triple-quoted strings blanked,
    and single-line strings too unless ``keep_strings``; newlines are kept."""
    out: list[str] = []
    i, n = 0, len(source)

    def blank(text: str) -> str:
        return "".join("\n" if c == "\n" else " " for c in text)

    while i < n:
        if source.startswith("#=", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if source.startswith("#=", j):
                    depth, j = depth + 1, j + 2
                elif source.startswith("=#", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(blank(source[i:j]))
            i = j
        elif source[i] == "#":
            j = source.find("\n", i)
            j = n if j < 0 else j
            out.append(blank(source[i:j]))
            i = j
        elif source.startswith('"""', i):
            j = source.find('"""', i + 3)
            j = n if j < 0 else j + 3
            out.append(blank(source[i:j]))
            i = j
        elif source[i] == '"':
            j = i + 1
            while j < n and source[j] != '"':
                j += 2 if source[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(source[i:j] if keep_strings else blank(source[i:j]))
            i = j
        else:
            out.append(source[i])
            i += 1
    return "".join(out)


def _closing(text: str, start: int) -> int:
    """Index just past the bracket matching the opening one at ``start``."""
    pairs = {"(": ")", "[": "]", "{": "}"}
    stack = [pairs[text[start]]]
    i = start + 1
    while i < len(text) and stack:
        c = text[i]
        if c in pairs:
            stack.append(pairs[c])
        elif stack and c == stack[-1]:
            stack.pop()
        i += 1
    if stack:
        raise ValueError(f"unbalanced bracket at offset {start}")
    return i


def _split_top(text: str, sep: str) -> list[str]:
    """``text`` split at the separator ``sep`` outside brackets."""
    parts, depth, current = [], 0, []
    for c in text:
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        if c == sep and depth == 0:
            parts.append("".join(current))
            current = []
        else:
            current.append(c)
    parts.append("".join(current))
    return parts


@dataclass(frozen=True)
class Method:
    """One method: ``required`` positional arguments, at most ``maximum`` (None: varargs)."""

    name: str
    required: int
    maximum: int | None

    def accepts(self, count: int) -> bool:
        return count >= self.required and (self.maximum is None or count <= self.maximum)


def _method(name: str, args: str) -> Method:
    positional = _split_top(args, ";")[0]
    required, maximum, varargs = 0, 0, False
    for arg in _split_top(positional, ","):
        arg = arg.strip()
        if not arg:
            continue
        if arg.endswith("..."):
            varargs = True
            continue
        maximum += 1
        if not re.search(r"(?<![=<>!])=(?!=)", arg):
            required += 1
    return Method(name, required, None if varargs else maximum)


def julia_definitions(source: str) -> list[Method]:
    """Methods defined at top level or in modules: ``function name(args…)`` (any line span)
    and one-line ``name(args…) = …``; qualified names (``Base.f``) are not ours and skipped."""
    code = strip_julia(source)
    methods = []
    for match in re.finditer(rf"\bfunction\s+((?:{_NAME}\.)*{_NAME})\s*\(", code):
        if "." in match.group(1):
            continue
        start = match.end() - 1
        methods.append(_method(match.group(1), code[start + 1:_closing(code, start) - 1]))
    for match in re.finditer(rf"(?m)^[ \t]*({_NAME})\s*\(", code):
        start = match.end() - 1
        stop = _closing(code, start)
        rest = code[stop:].split("\n", 1)[0]
        if re.match(r"\s*(::\s*[^=]+?)?\s*(where\s+.+?)?\s*=(?!=)", rest):
            methods.append(_method(match.group(1), code[start + 1:stop - 1]))
    return methods


def julia_exports(source: str) -> set[str]:
    """Names in ``export a, b, …`` statements (which may span lines after a comma)."""
    code = strip_julia(source)
    names: set[str] = set()
    for match in re.finditer(rf"\bexport\s+({_NAME}(?:\s*,\s*{_NAME})*)", code):
        names.update(part.strip() for part in match.group(1).split(","))
    return names


def julia_includes(source: str) -> list[str]:
    """Files named by ``include("…")``."""
    return re.findall(r'\binclude\(\s*"([^"]+)"\s*\)', strip_julia(source, keep_strings=True))


def julia_imports(source: str) -> set[str]:
    """Top-level package names of ``using``/``import`` statements (relative ones skipped)."""
    code = strip_julia(source)
    names: set[str] = set()
    for match in re.finditer(r"(?m)^\s*(?:using|import)\s+([^\n]+)", code):
        clause = match.group(1)
        if ":" in clause:
            clause = clause.split(":", 1)[0]
        for part in clause.split(","):
            part = part.strip()
            if part and not part.startswith("."):
                names.add(part.split(".")[0])
    return names


def adapter_calls(source: str, holder: str = "_jl") -> dict[str, set[int]]:
    """``self.<holder>.<name>(…)`` calls in Python source: name → positional-argument counts.

    Keyword arguments and ``*args`` are refused (their arity cannot be checked here)."""
    calls: dict[str, set[int]] = {}
    for node in ast.walk(ast.parse(source)):
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
            continue
        owner = node.func.value
        if (isinstance(owner, ast.Attribute) and owner.attr == holder
                and isinstance(owner.value, ast.Name) and owner.value.id == "self"):
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise ValueError(f"call of {node.func.attr} with keywords or *args")
            calls.setdefault(node.func.attr, set()).add(len(node.args))
    return calls


def check_calls(calls: dict[str, set[int]], methods: list[Method], exports: set[str]
                ) -> list[str]:
    """Problems: a called function not defined, not exported, or with no method of that arity;
    an exported name that is not defined."""
    defined: dict[str, list[Method]] = {}
    for method in methods:
        defined.setdefault(method.name, []).append(method)
    problems = []
    for name, counts in sorted(calls.items()):
        if name not in defined:
            problems.append(f"{name}: called but not defined")
            continue
        if name not in exports:
            problems.append(f"{name}: called but not exported")
        for count in sorted(counts):
            if not any(m.accepts(count) for m in defined[name]):
                problems.append(f"{name}: called with {count} arguments, no such method")
    problems += [f"{name}: exported but not defined" for name in sorted(exports - set(defined))]
    return problems


def _package_source() -> str:
    return "\n".join(p.read_text() for p in sorted((PACKAGE / "src").glob("*.jl")))


# ----------------------------------------------------------------- the real package
def test_every_adapter_call_is_defined_exported_and_of_matching_arity():
    source = _package_source()
    calls = adapter_calls(ADAPTER.read_text())
    assert set(calls) == PROTOCOL_CALLS  # the reader found every backend operation
    assert check_calls(calls, julia_definitions(source), julia_exports(source)) == []


def test_the_julia_arities_are_the_ones_the_adapter_uses():
    methods = {m.name: m for m in julia_definitions(_package_source())}
    # hand-read from julia/STMPCReach/src: positional parameters of each operation
    expected = {"step_hrep": 6, "split_hrep": 6, "has_interior_hrep": 3, "is_empty_hrep": 2,
                "is_covered_hrep": 6, "intersection_hrep": 4, "contains_hrep": 4}
    for name, count in expected.items():
        assert (methods[name].required, methods[name].maximum) == (count, count), name
    assert (methods["chebyshev_radius_hrep"].required,
            methods["chebyshev_radius_hrep"].maximum) == (2, 3)


def test_the_module_includes_every_source_file_and_the_adapter_loads_it():
    from stmpc.reach.julia_backend import package_source

    main = PACKAGE / "src" / "STMPCReach.jl"
    assert package_source({}) == main
    assert re.search(r"(?m)^module STMPCReach\b", strip_julia(main.read_text()))
    included = set(julia_includes(main.read_text()))
    others = {p.name for p in (PACKAGE / "src").glob("*.jl")} - {main.name}
    assert included == others
    assert all((PACKAGE / "src" / name).is_file() for name in included)


def _deps(path: Path) -> tuple[dict[str, str], dict[str, str]]:
    data = tomllib.loads(path.read_text())
    return data.get("deps", {}), data.get("compat", {})


def test_package_environment_and_juliapkg_manifests_agree():
    pkg_deps, pkg_compat = _deps(PACKAGE / "Project.toml")
    env_deps, env_compat = _deps(ROOT / "Project.toml")
    juliapkg = json.loads((ROOT / "python" / "stmpc" / "juliapkg.json").read_text())
    provisioned = juliapkg["packages"]
    # every package dependency (stdlibs aside) is provisioned by juliapkg with the same UUID
    # and compat bounds, and is in the project's environment, which adds PythonCall
    for name, uuid in pkg_deps.items():
        assert env_deps.get(name) == uuid, name
        assert env_compat.get(name) == pkg_compat.get(name), name
        if name in STDLIBS:
            continue
        assert provisioned[name]["uuid"] == uuid, name
        assert provisioned[name]["version"] == pkg_compat[name], name
    assert set(provisioned) == (set(pkg_deps) - STDLIBS) | {"PythonCall"}
    assert set(env_deps) - set(pkg_deps) == {"PythonCall"}
    assert provisioned["PythonCall"]["uuid"] == env_deps["PythonCall"]
    # every dependency has compat bounds, and Julia itself too
    for deps, compat in ((pkg_deps, pkg_compat), (env_deps, env_compat)):
        assert set(deps) <= set(compat)
        assert "julia" in compat
    # the extra test dependency of the package is declared
    data = tomllib.loads((PACKAGE / "Project.toml").read_text())
    assert data["targets"]["test"] == ["Test"] and "Test" in data["extras"]
    for uuid in list(pkg_deps.values()) + list(env_deps.values()):
        assert re.fullmatch(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", uuid)


def test_the_package_imports_only_its_declared_dependencies():
    declared, _ = _deps(PACKAGE / "Project.toml")
    assert julia_imports(_package_source()) <= set(declared)
    from stmpc.reach.julia_backend import JULIA_PACKAGES

    assert set(JULIA_PACKAGES) <= set(declared)


def _majors(spec: str) -> set[int]:
    """Major versions ≥ 1 admitted by a Julia compat spec made of caret entries ("3, 4.1")."""
    majors = set()
    for entry in spec.split(","):
        entry = entry.strip()
        assert re.fullmatch(r"\d+(\.\d+){0,2}", entry), f"not a caret entry: {entry!r}"
        majors.add(int(entry.split(".")[0]))
    return majors


def test_pythoncall_is_pinned_to_the_juliacall_release_and_lazysets_7_is_allowed():
    # juliacall X.Y.Z refuses to start with any PythonCall but X.Y.Z (its own juliapkg.json
    # says "=X.Y.Z"), so the pyproject pin and both PythonCall entries name one release
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (requirement,) = data["project"]["optional-dependencies"]["julia"]
    match = re.fullmatch(r"juliacall==(\d+\.\d+\.\d+)", requirement.replace(" ", ""))
    assert match, requirement
    release = match.group(1)
    _, env_compat = _deps(ROOT / "Project.toml")
    juliapkg = json.loads((ROOT / "python" / "stmpc" / "juliapkg.json").read_text())
    assert env_compat["PythonCall"] == f"={release}"
    assert juliapkg["packages"]["PythonCall"]["version"] == f"={release}"
    # the current LazySets major is admitted (the code is checked against its 7.0 source)
    _, pkg_compat = _deps(PACKAGE / "Project.toml")
    assert {6, 7} <= _majors(pkg_compat["LazySets"])


def test_majors_reader_refuses_what_it_cannot_read():
    assert _majors("3, 4.1, 7") == {3, 4, 7}
    with pytest.raises(AssertionError):
        _majors("0.9 - 1")


def test_juliapkg_json_ships_with_the_package():
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "juliapkg.json" in data["tool"]["setuptools"]["package-data"]["stmpc"]
    assert "juliacall" in " ".join(data["project"]["optional-dependencies"]["julia"])


# ----------------------------------------------------------------- the reader can fail
_WRONG = '''
module Fake
export good, short, missing_one,
       vararg_ok
"""
    fake_in_docstring(a, b) = 1
"""
function good(a::AbstractMatrix{Float64},
              b; kw=1)
    msg = "function in_a_string(x) = 1"
    return a
end
short(a, b=2) = a
hidden(a) = a
# commented(a) = a
#= block(a) = a =#
function vararg_ok(a, rest...)
    return a
end
function Base.isempty(x::Int)
    return true
end
compare(a) == 1
end
'''


def test_reader_on_a_deliberately_wrong_snippet():
    methods = julia_definitions(_WRONG)
    names = {m.name for m in methods}
    assert names == {"good", "short", "hidden", "vararg_ok"}
    by_name = {m.name: m for m in methods}
    assert (by_name["good"].required, by_name["good"].maximum) == (2, 2)
    assert (by_name["short"].required, by_name["short"].maximum) == (1, 2)
    assert (by_name["vararg_ok"].required, by_name["vararg_ok"].maximum) == (1, None)
    assert julia_exports(_WRONG) == {"good", "short", "missing_one", "vararg_ok"}
    calls = {"good": {2}, "short": {3}, "hidden": {1}, "vararg_ok": {7}, "ghost": {1}}
    problems = check_calls(calls, methods, julia_exports(_WRONG))
    assert problems == [
        "ghost: called but not defined",
        "hidden: called but not exported",
        "short: called with 3 arguments, no such method",
        "missing_one: exported but not defined",
    ]


def test_adapter_reader_sees_positional_counts_and_refuses_keywords():
    source = (
        "class B:\n"
        "    def f(self, x):\n"
        "        self._jl.one(x, x)\n"
        "        self._jl.one(x)\n"
        "        other._jl.two(x)\n"
        "        self.jl.three(x)\n"
    )
    assert adapter_calls(source) == {"one": {1, 2}}
    with pytest.raises(ValueError):
        adapter_calls("class B:\n    def f(self):\n        self._jl.one(tol=1)\n")


# ----------------------------------------------------------------- lint
_LINT = ROOT / "scripts" / "lint_julia.py"
needs_fatou = pytest.mark.skipif(shutil.which("fatou") is None,
                                 reason="fatou (pip install fatou) is not installed")


def _lint(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(_LINT), *args], capture_output=True, text=True,
                          timeout=120, check=False)


@needs_fatou
def test_fatou_lint_of_the_repository_is_clean():
    result = _lint("--strict")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 error(s), 0 other finding(s)" in result.stdout


@needs_fatou
def test_lint_script_fails_on_a_parse_error_and_on_nothing_to_lint(tmp_path):
    (tmp_path / "good.jl").write_text("f(x) = x + 1\n")
    assert _lint(str(tmp_path)).returncode == 0
    (tmp_path / "bad.jl").write_text("function f(x)\n    return x +\nend\n")
    result = _lint(str(tmp_path))
    assert result.returncode == 1
    assert "bad.jl:2:" in result.stdout and "parse-error" in result.stdout
    empty = tmp_path / "empty"
    empty.mkdir()
    assert _lint(str(empty)).returncode == 2
