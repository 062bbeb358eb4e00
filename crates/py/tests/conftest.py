"""Shared helpers: the repository root and the `impadm` CLI binary to compare with."""

import os
import pathlib
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _cli():
    """The CLI: $IMPADM_BIN, else target/debug or target/release, else build it."""
    env = os.environ.get("IMPADM_BIN")
    if env and pathlib.Path(env).is_file():
        return [env]
    for p in (ROOT / "target/debug/impadm", ROOT / "target/release/impadm"):
        if p.is_file():
            return [str(p)]
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail("no impadm binary: set IMPADM_BIN or run cargo build -p impadm-cli")
    subprocess.run([cargo, "build", "--quiet", "-p", "impadm-cli"], cwd=ROOT, check=True)
    return [str(ROOT / "target/debug/impadm")]


@pytest.fixture(scope="session")
def cli():
    """Runs `impadm ARGS…` in the repository root; returns the CompletedProcess."""
    exe = _cli()

    def run(*args, check=True):
        return subprocess.run(
            exe + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True, check=check
        )

    return run


@pytest.fixture
def root():
    return ROOT
