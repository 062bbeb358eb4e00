#!/usr/bin/env bash
# The tests: the Rust workspace (cargo test --workspace), then the Python package in a virtual
# environment it creates by itself (.venv: maturin, numpy, pytest, mujoco and ray[tune] from
# crates/py/requirements-test.txt), built and installed with maturin, tested with pytest
# (crates/py/tests, and mujoco/tests and python/tests when they exist). The Ray tests
# (crates/py/tests/test_ray.py, docs/RAY.md) start a two-node Ray cluster on this machine and end
# with `ray stop --force`, which stops every Ray process of the machine.
#
#   IMPADM_SKIP_PYTHON=1   the Rust-only path (no Python needed)
#   IMPADM_SKIP_RAY=1      skip the Ray tests (beside a Ray cluster of your own)
#   CARGO_TEST_ARGS="…"    extra arguments for cargo test (with CI set: --locked)
#   PYTHON=python3.11      the interpreter that creates .venv (default python3)
set -euo pipefail
cd "$(dirname "$0")"

cargo_args=()
if [ -n "${CI:-}" ]; then cargo_args+=(--locked); fi
# shellcheck disable=SC2206 # word splitting of the extra arguments is intended
if [ -n "${CARGO_TEST_ARGS:-}" ]; then cargo_args+=(${CARGO_TEST_ARGS}); fi

echo "== cargo test --workspace ${cargo_args[*]}"
cargo test --workspace "${cargo_args[@]}"

if [ "${IMPADM_SKIP_PYTHON:-0}" = 1 ]; then
  echo "== Python tests skipped (IMPADM_SKIP_PYTHON=1)"
  exit 0
fi

start=$(date +%s)
venv="$PWD/.venv"
if [ ! -x "$venv/bin/python" ]; then
  echo "== creating $venv"
  "${PYTHON:-python3}" -m venv "$venv"
fi
echo "== pip install -r crates/py/requirements-test.txt"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r crates/py/requirements-test.txt

echo "== maturin develop (profile wheel: release without LTO)"
maturin_args=()
if [ -n "${CI:-}" ]; then maturin_args+=(--locked); fi
VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" \
  "$venv/bin/maturin" develop --quiet -m crates/py/Cargo.toml "${maturin_args[@]}"

suites=(crates/py/tests)
for d in mujoco/tests python/tests; do
  if [ -d "$d" ]; then suites+=("$d"); fi
done
echo "== pytest ${suites[*]}"
# The CLI binary that cargo test built, for the tests that compare with `impadm simulate`
# (in CARGO_TARGET_DIR when that is set).
IMPADM_BIN="${IMPADM_BIN:-${CARGO_TARGET_DIR:-$PWD/target}/debug/impadm}" "$venv/bin/python" -m pytest -q "${suites[@]}"
echo "== Python part: $(( $(date +%s) - start )) s (venv, build, pytest)"
