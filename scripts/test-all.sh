#!/usr/bin/env bash
# Runs every test of the project: formatting, lints, the Rust suite, the no_std build check and
# (once the package exists) the Python suite. `.ci/run` calls exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
echo "== cargo test"
cargo test --workspace
echo "== no_std build check"
cargo build -p flexkin --no-default-features
cargo build --manifest-path crates/flexkin-nostd-check/Cargo.toml --target-dir target/nostd-check

echo "== Python package: fresh venv, pip install .[test], pytest"
venv="${FLEXKIN_VENV:-.venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet ".[test]"
"$venv/bin/python" -m pytest
echo "== mypy --strict: the package (against its stubs) and the tests"
"$venv/bin/python" -m mypy
"$venv/bin/python" -m mypy --strict --ignore-missing-imports python/tests
