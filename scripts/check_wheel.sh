#!/usr/bin/env bash
# Build the wheel, install it into a fresh virtual environment (its dependencies from PyPI, no
# system site-packages), and run packaged scenarios by name from a folder outside the checkout.
#
#   bash scripts/check_wheel.sh            # wheel: stmpc scenarios / check drone / run drone
#   bash scripts/check_wheel.sh --sdist    # also: unpack the sdist and run its fast tests
#
# Needs `build` (in the test extra). Exits non-zero on the first failure.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/stmpc-wheel.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
unset PYTHONPATH  # the venv must see the installed wheel only

echo "== build (sdist and wheel) into $WORK/dist"
python3 -m build --outdir "$WORK/dist" "$ROOT" > "$WORK/build.log" 2>&1 \
    || { cat "$WORK/build.log"; exit 1; }
if grep -i "license" "$WORK/build.log" | grep -iq "warn\|deprecat"; then
    grep -i "license" "$WORK/build.log"; echo "license warnings in the build"; exit 1
fi
WHEEL="$(ls "$WORK"/dist/stmpc-*.whl)"
SDIST="$(ls "$WORK"/dist/stmpc-*.tar.gz)"

echo "== fresh venv, install $(basename "$WHEEL")"
python3 -m venv "$WORK/venv"
PY="$WORK/venv/bin/python"
"$PY" -m pip install -q --upgrade pip
"$PY" -m pip install -q "$WHEEL"

cd "$WORK"  # outside the checkout: nothing of the source tree is on the path
export STMPC_CACHE_DIR="$WORK/cache"
"$PY" - <<'PYCODE'
import pathlib, sys
import stmpc, stmpc.scenarios
where = pathlib.Path(stmpc.__file__).resolve()
assert pathlib.Path(sys.prefix).resolve() in where.parents, f"stmpc imported from {where}"
assert "drone" in stmpc.scenarios.names(), stmpc.scenarios.names()
assert pathlib.Path(sys.prefix).resolve() in stmpc.scenarios.path("drone").resolve().parents
print(f"stmpc {stmpc.__version__} from {where.parent}")
PYCODE
"$WORK/venv/bin/stmpc" scenarios
"$WORK/venv/bin/stmpc" check drone
"$WORK/venv/bin/stmpc" run drone --runs 1

if [[ "${1:-}" == "--sdist" ]]; then
    echo "== sdist: unpack $(basename "$SDIST") and run its fast tests"
    tar xzf "$SDIST" -C "$WORK"
    SRC="$(ls -d "$WORK"/stmpc-*/)"
    "$PY" -m pip install -q "$SRC[test]"
    (cd "$SRC" && "$PY" -m pytest -q -x -m "not slow" -p no:cacheprovider \
        tests/test_cli.py tests/experiments/test_scenario_file.py tests/spec tests/plotting \
        tests/systems tests/experiments/test_packaged_scenarios.py)
fi
echo "== wheel check passed"
