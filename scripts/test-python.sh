#!/bin/sh
# The Python bindings' tests (crates/vsao-py/tests): a virtual environment under target/, the
# bindings built and installed into it by pip (maturin, from crates/vsao-py/pyproject.toml; pip
# fetches maturin, so this needs PyPI) with pytest and numpy, then pytest. The tests compare
# against the `vsao` binary, built here if `cargo test --workspace` has not built it.
set -eu
cd "$(dirname "$0")/.."
if ! command -v python3 >/dev/null 2>&1; then
    echo "test-python: python3 (3.9 or later) is needed for the Python bindings' tests" >&2
    exit 1
fi
sh scripts/ensure-driver.sh
venv=target/python-venv
# A venv made where ensurepip was missing has a python but no pip: made again.
if ! "$venv/bin/python" -m pip --version >/dev/null 2>&1; then
    rm -rf "$venv"
    python3 -m venv "$venv" || { echo "test-python: python3 -m venv failed (on Debian: apt-get install python3-venv)" >&2; exit 1; }
fi
pip="$venv/bin/python -m pip --quiet --disable-pip-version-check"
# pip before 21.3 builds a copy of the folder elsewhere, where ../vsao does not exist.
$pip install --upgrade "pip>=21.3"
$pip install ./crates/vsao-py pytest numpy
cargo build --quiet -p vsao-cli
VSAO_CLI="$PWD/target/debug/vsao" "$venv/bin/python" -m pytest -q crates/vsao-py/tests
