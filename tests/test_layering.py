"""Every import inside the package points down the layers of docs/DESIGN.md ("Package
layout"), and no two packages import each other. Imports inside functions count too."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "stmpc"

#: Bottom to top; a package may import only packages of a lower layer, or its own.
LAYERS = [
    {"errors", "tolerances"},
    {"scenarios"},
    {"spec", "geometry"},
    {"semantics"},
    {"problem"},
    {"planning"},
    {"reach"},
    {"io"},
    {"control"},
    {"plotting"},
    {"experiments"},
    {"cli"},
    {"__main__"},
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _unit(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            parts = node.module.split(".")
            if parts[0] == "stmpc" and len(parts) > 1:
                out.add(parts[1])
            elif parts == ["stmpc"]:
                out.update(a.name for a in node.names if a.name in RANK)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "stmpc" and len(parts) > 1:
                    out.add(parts[1])
    return out


def test_every_package_has_a_layer():
    units = {_unit(p) for p in PACKAGE.rglob("*.py")} - {"__init__"}
    assert units <= set(RANK), f"packages without a layer: {sorted(units - set(RANK))}"


def test_imports_point_down():
    upward = []
    for path in sorted(PACKAGE.rglob("*.py")):
        unit = _unit(path)
        if unit == "__init__":  # the top-level lazy re-exports
            continue
        for target in _imports(path):
            if target != unit and target in RANK and RANK[target] >= RANK[unit]:
                upward.append(f"{path.relative_to(PACKAGE)} imports stmpc.{target}")
    assert not upward, "imports that point up or sideways:\n" + "\n".join(upward)
