"""A fresh virtual environment with some of the workspace's distributions installed, as a
user's ``pip install`` gives them (not the workspace's editable ones): for the tests that
check a distribution installs and works alone."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from project_paths import ROOT


def uv() -> str:
    """The uv that `make venv` installs (or one on PATH)."""
    tool = ROOT / "build" / "tools" / "bin" / "uv"
    found = str(tool) if tool.exists() else shutil.which("uv")
    if found is None:
        pytest.fail("uv not found: `make venv` installs it in build/tools")
    return found


def fresh_venv(folder: Path, *packages: str) -> Path:
    """A new venv in ``folder`` with ``packages/<name>`` of each name installed; its python."""
    python = folder / "bin" / "python"
    subprocess.run([uv(), "venv", "-q", "--python", sys.executable, str(folder)], check=True,
                   timeout=120)
    install = [uv(), "pip", "install", "-q", "--python", str(python),
               *(str(ROOT / "packages" / name) for name in packages)]
    # from uv's cache when it has every wheel (as on a machine that ran `make venv`), else
    # from the package registry
    done = subprocess.run([*install, "--offline"], capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        done = subprocess.run(install, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return python
