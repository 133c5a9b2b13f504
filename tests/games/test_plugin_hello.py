"""examples/plugin-hello, a third-party plugin distribution, installed into a fresh virtual
environment beside the engine: ``sinewy plugins`` finds it through its entry point, and a game
that knows nothing of it (sinewy invaders) draws its overlay."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
UV = ROOT / "build" / "tools" / "bin" / "uv"
ENGINE = ("core", "render", "input", "fonts", "collision")  # what sinewy invaders uses
pytestmark = pytest.mark.gl


def sh(*args, **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600,
                          **kwargs)
    assert done.returncode == 0, (args, done.stdout[-2000:], done.stderr[-3000:])
    return done


def frame(venv: Path, tmp_path: Path, name: str) -> np.ndarray:
    still = tmp_path / f"{name}.png"
    env = {**os.environ, "INVADERS_HISCORE": str(tmp_path / f"{name}.json"),
           "XDG_CONFIG_HOME": str(tmp_path / "config")}
    sh(venv / "bin" / "sinewy", "run", ROOT / "games" / "invaders", "--headless", "--frames",
       "40", "--record", still, cwd=tmp_path, env=env)
    with Image.open(still) as image:
        return np.asarray(image.convert("RGB")).astype(int)


def test_installed_plugin_draws_on_a_game_with_no_change(headless, tmp_path: Path) -> None:
    if not UV.exists():
        pytest.skip(f"{UV} is missing: `make venv` installs it")
    env = {**os.environ, "UV_PYTHON_DOWNLOADS": "never", "VIRTUAL_ENV": ""}
    env.pop("UV_PROJECT_ENVIRONMENT", None)
    venv = tmp_path / "venv"
    sh(UV, "venv", "-q", "--python", sys.executable, venv, env=env)
    python = venv / "bin" / "python"
    sh(UV, "pip", "install", "-q", "--python", python,
       *(ROOT / "packages" / name for name in ENGINE), env=env)
    without = frame(venv, tmp_path, "without")
    listed = sh(venv / "bin" / "sinewy", "plugins").stdout
    assert "hello" not in listed

    sh(UV, "pip", "install", "-q", "--python", python, ROOT / "examples" / "plugin-hello",
       env=env)
    listed = sh(venv / "bin" / "sinewy", "plugins").stdout
    row = next(line for line in listed.splitlines() if line.startswith("hello "))
    assert row.split()[1:4] == ["0.1.0", "sinewy-plugin-hello", "fonts"] and row.endswith("ok")
    systems = sh(venv / "bin" / "sinewy", "run", ROOT / "games" / "invaders", "--list-systems",
                 cwd=tmp_path).stdout
    assert any(line.split()[1:3] == ["hello", "sinewy_hello.draw_overlay"]
               for line in systems.splitlines()), systems
    with_overlay = frame(venv, tmp_path, "with")

    changed = np.abs(with_overlay - without).max(axis=2) > 40
    rows, columns = np.nonzero(changed)
    height, width = without.shape[:2]
    assert len(rows) > 100, "the overlay drew text"
    # only in the bottom-right corner: one line of the pixel font (10 high), 4 pixels from the edges
    assert rows.min() >= height - 4 - 10 and rows.max() <= height - 4
    assert columns.min() >= width // 2 and columns.max() <= width - 4
    assert without.shape == with_overlay.shape
