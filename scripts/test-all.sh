#!/usr/bin/env bash
# Every test, Rust and Python, from a fresh clone with only a Rust toolchain and CPython 3.11:
#   1. `cargo test --workspace --release` (unit, doc, property and statistical validation
#      tests; it also builds the `arsim` binary the Python tests compare with), then the
#      fast unit tests of the crates without faer once more in debug (overflow checks,
#      debug assertions),
#   2. a virtual environment `.venv` (created once, git-ignored) with the pinned test
#      requirements, the package `arsim` built by maturin from crates/ar-python and installed,
#   3. pytest over crates/ar-python/tests (warnings are errors).
# Environment: PYTHON (default python3.11, else python3), VENV (default .venv).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
export CARGO_TERM_COLOR=${CARGO_TERM_COLOR:-never}

python=${PYTHON:-$(command -v python3.11 || command -v python3)}
venv=${VENV:-.venv}
case $venv in /*) ;; *) venv=$root/$venv ;; esac

echo "== cargo test --workspace --release"
cargo test --workspace --release

# The fast unit tests once more in the debug profile (overflow checks, debug assertions) for
# the crates without faer: ~140 s to build with one job, ~1 s to run.
echo "== unit tests (debug)"
cargo test -p ar-core -p ar-particles -p ar-spde -p ar-coupling -p ar-driver --lib

echo "== python environment ($venv)"
if [[ ! -x $venv/bin/python ]]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r crates/ar-python/requirements-test.txt

echo "== build and install arsim (maturin)"
# maturin is called by pip from the venv's bin; --no-build-isolation uses the pinned one.
PATH="$venv/bin:$PATH" "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  --no-build-isolation --no-deps --force-reinstall ./crates/ar-python

echo "== pytest"
cd crates/ar-python
ARSIM_BIN="$root/target/release/arsim" "$venv/bin/python" -m pytest -p no:cacheprovider tests
