"""Shared fixtures: the command-line binary whose JSON the package must reproduce."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _binary() -> pathlib.Path:
    env = os.environ.get("SKIDPAD_BIN")
    if env:
        return pathlib.Path(env)
    for p in (ROOT / "target" / "release" / "skidpad", ROOT / "target" / "debug" / "skidpad"):
        if p.exists():
            return p
    pytest.skip("no skidpad binary built (cargo build) and SKIDPAD_BIN not set")


@pytest.fixture(scope="session")
def cli():
    """Runs the command line and returns its parsed JSON (stdout)."""
    exe = _binary()

    def run(*args: str):
        out = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    run.exe = exe
    return run


@pytest.fixture(scope="session")
def root():
    return ROOT
