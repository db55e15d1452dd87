"""Shared fixtures: one renderer for the session (it picks the adapter and builds its pipelines
once), and the `vsao` command-line tool to check the bindings against."""

import os
import pathlib
import shutil

import pytest

import vsao

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def renderer():
    return vsao.Renderer()


@pytest.fixture(scope="session")
def cli():
    """The `vsao` binary: $VSAO_CLI, else the workspace's build (scripts/test-python.sh builds it)."""
    for candidate in (os.environ.get("VSAO_CLI"), ROOT / "target" / "debug" / "vsao", ROOT / "target" / "release" / "vsao", shutil.which("vsao")):
        if candidate and pathlib.Path(candidate).is_file():
            return str(candidate)
    raise RuntimeError("no vsao binary: set VSAO_CLI or run `cargo build -p vsao-cli` first")
