#!/usr/bin/env bash
# The Python package's test suite, as CI runs it: a fresh venv; the README's own install line
# (the wheel built from this checkout, maturin from PyPI as its PEP 517 backend) and then the
# README's Python blocks, each as a script, with nothing else installed (readme-blocks.py);
# then the test dependencies from PyPI, the stubs checked against the built module
# (mypy.stubtest) and ruff, the CLI built for the comparisons, and pytest.
#
#   python/run-tests.sh [pytest args…]
#
# Environment: PYTHON (default python3), SMCBENCH_VENV (default: a new temporary directory),
# SMCBENCH_BIN (the CLI the comparisons run; default: built here in release),
# CARGO_TARGET_DIR (shared by the CLI build and maturin when set), SMCBENCH_PY_STAGE: `build`
# (the venv, the install line, the README blocks and the static checks, then stop) or `test`
# (pytest only, in the SMCBENCH_VENV a `build` stage made): CI runs the build while the Rust
# tests build, and pytest once they have built the CLI; unset, both.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
python="${PYTHON:-python3}"
venv="${SMCBENCH_VENV:-$(mktemp -d -t smcbench-venv.XXXXXX)/venv}"
stage="${SMCBENCH_PY_STAGE:-all}"
case "$stage" in
    all | build | test) ;;
    *) echo "run-tests.sh: SMCBENCH_PY_STAGE=$stage: one of build, test (unset: both)" >&2; exit 2 ;;
esac

if [ "$stage" != test ]; then
echo "== fresh venv in $venv"
"$python" -m venv "$venv"
pip=("$venv/bin/python" -m pip --disable-pip-version-check)

echo "== the README's install line, then its Python blocks as scripts (readme-blocks.py)"
timeout 2400 "$python" "$here/readme-blocks.py" "$venv"

echo "== test dependencies"
timeout 600 "${pip[@]}" install pytest numpy pandas pyarrow scipy tables dask distributed matplotlib mypy ruff

echo "== the extension's stubs against the built module (mypy.stubtest), mypy, ruff"
# from the checkout's root: the installed package is checked, not python/smcbench
(cd "$root" && timeout 300 "$venv/bin/python" -m mypy.stubtest smcbench --mypy-config-file python/pyproject.toml)
(cd "$here" && timeout 300 "$venv/bin/python" -m mypy smcbench --config-file pyproject.toml)
(cd "$root" && timeout 120 "$venv/bin/ruff" check --config python/pyproject.toml python/)
fi
[ "$stage" != build ] || exit 0
if [ ! -x "$venv/bin/pytest" ]; then
    echo "run-tests.sh: no pytest in $venv: run the build stage first (SMCBENCH_PY_STAGE=build)" >&2
    exit 2
fi

if [ -n "${SMCBENCH_BIN:-}" ]; then
    echo "== the CLI, for the comparisons: $SMCBENCH_BIN (SMCBENCH_BIN)"
else
    echo "== the CLI, for the comparisons"
    (cd "$root" && cargo build --release -p smcbench)
    target="${CARGO_TARGET_DIR:-$root/target}"
    export SMCBENCH_BIN="$target/release/smcbench"
fi

echo "== pytest"
# from the checkout's root, so that the installed package (not python/smcbench) is imported
cd "$root"
exec timeout 1800 "$venv/bin/pytest" -q python/tests "$@"
