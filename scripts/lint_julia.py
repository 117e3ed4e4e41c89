"""Lint every Julia file of the repository with fatou; fail on parse errors and error findings.

Usage: ``python scripts/lint_julia.py [--strict] [PATH ...]`` (default PATH: the repository
root). fatou (``pip install fatou``, in the ``test`` extra) parses Julia without running it.
``fatou lint`` exits 1 for any finding, warnings included, and also when it cannot read a
path, so the exit code alone cannot tell an error from a warning: this script reads its JSON
report instead (one object per finding, with ``rule``, ``severity``, ``path``, ``range`` and
``message.body``) and exits

* 0 when there is no error-level finding (warnings are printed; ``--strict`` fails on them),
* 1 when fatou reports an error-level finding (``parse-error`` is one),
* 2 when fatou is missing, no ``.jl`` file was found, or fatou failed without a report.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SKIP_DIRS = {".git", ".venv", "venv", "node_modules", "build", "dist", "__pycache__"}


def julia_files(paths: list[Path]) -> list[Path]:
    """Every ``.jl`` file under ``paths`` (files given directly are kept), sorted."""
    found: set[Path] = set()
    for path in paths:
        if path.is_file() and path.suffix == ".jl":
            found.add(path)
        elif path.is_dir():
            for candidate in path.rglob("*.jl"):
                parts = candidate.relative_to(path).parts
                if not any(p in SKIP_DIRS or p.startswith(".") for p in parts[:-1]):
                    found.add(candidate)
    return sorted(found)


def run_fatou(fatou: str, files: list[Path]) -> tuple[int, list[dict], str]:
    """``fatou lint --output json`` over ``files``: exit code, findings, stderr."""
    proc = subprocess.run([fatou, "lint", "--output", "json", *map(str, files)],
                          capture_output=True, text=True, check=False)
    try:
        findings = json.loads(proc.stdout) if proc.stdout.strip() else []
    except json.JSONDecodeError:
        findings = None
    if not isinstance(findings, list):
        return proc.returncode, [], proc.stderr + proc.stdout
    return proc.returncode, findings, proc.stderr


def position(path: str, offset: object) -> str:
    """``line:column`` (1-based) of a byte ``offset`` into ``path``, or ``?``."""
    try:
        data = Path(path).read_bytes()[: int(offset)]
    except (OSError, TypeError, ValueError):
        return "?"
    line = data.count(b"\n") + 1
    column = len(data) - (data.rfind(b"\n") + 1) + 1
    return f"{line}:{column}"


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit code described in the module docstring."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[ROOT])
    parser.add_argument("--strict", action="store_true", help="fail on warnings too")
    args = parser.parse_args(argv)
    fatou = shutil.which("fatou")
    if fatou is None:
        print("lint_julia: fatou is not installed (pip install fatou)", file=sys.stderr)
        return 2
    files = julia_files(args.paths)
    if not files:
        print(f"lint_julia: no .jl file under {', '.join(map(str, args.paths))}",
              file=sys.stderr)
        return 2
    code, findings, stderr = run_fatou(fatou, files)
    if code != 0 and not findings:
        print(f"lint_julia: fatou failed (exit {code}) without a report:\n{stderr}",
              file=sys.stderr)
        return 2
    errors = [f for f in findings if f.get("severity") == "error"]
    others = [f for f in findings if f.get("severity") != "error"]
    for finding in errors + others:
        message = finding.get("message", {})
        body = message.get("body", "") if isinstance(message, dict) else str(message)
        where = position(finding.get("path", ""), finding.get("range", {}).get("start"))
        print(f"{finding.get('path')}:{where}: {finding.get('severity')}"
              f"[{finding.get('rule')}] {body}")
    print(f"lint_julia: {len(files)} file(s), {len(errors)} error(s), "
          f"{len(others)} other finding(s)")
    if errors or (args.strict and others):
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
