#!/bin/sh
# The Python bindings' tests (crates/vsao-py/tests): a virtual environment under target/, the
# bindings built and installed into it by pip (maturin, from crates/vsao-py/pyproject.toml) with
# pytest and numpy, then pytest. The tests compare against the `vsao` binary, built here if
# `cargo test --workspace` has not built it.
set -eu
cd "$(dirname "$0")/.."
if ! command -v python3 >/dev/null 2>&1; then
    echo "test-python: python3 (3.9 or later) is needed for the Python bindings' tests" >&2
    exit 1
fi
venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check ./crates/vsao-py pytest numpy
cargo build --quiet -p vsao-cli
VSAO_CLI="$PWD/target/debug/vsao" "$venv/bin/python" -m pytest -q crates/vsao-py/tests
