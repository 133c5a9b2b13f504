"""sinewy-fonts installed alone (with core and render from their folders) into a fresh virtual
environment renders text headless, and its plugin is found through the entry point."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from sinewy.fonts.pixelfont import GLYPHS

ROOT = Path(__file__).resolve().parents[2]
UV = ROOT / "build" / "tools" / "bin" / "uv"
SCRIPT = """
import sys
import numpy as np
from sinewy.core.app import App
from sinewy.core.plugin import DefaultPlugins
from sinewy.fonts import FontsPlugin, Text
from sinewy.render import Camera2D, Recorder
import sinewy.fonts

assert "site-packages" in sinewy.fonts.__file__, sinewy.fonts.__file__  # not the workspace's
app = App([DefaultPlugins()], headless=True)
app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
app.spawn(Text("HI", position=(2, 2)))
recorder = Recorder()
app.insert_resource(recorder)
app.run(frames=1)
assert any(isinstance(p, FontsPlugin) for p in app.plugins), app.plugins
frame = recorder.frames[-1]
lit = np.argwhere(frame.max(axis=2) == 255)
print(len(lit), lit[:, 1].min(), lit[:, 1].max())
"""


@pytest.mark.gl
def test_fonts_installs_and_renders_alone(tmp_path: Path, headless) -> None:
    if not UV.exists():
        pytest.skip(f"{UV} is missing: `make venv` installs it")
    env = {**os.environ, "UV_PYTHON_DOWNLOADS": "never", "VIRTUAL_ENV": ""}
    env.pop("UV_PROJECT_ENVIRONMENT", None)
    venv = tmp_path / "venv"
    subprocess.run([UV, "venv", "-q", "--python", sys.executable, venv], check=True, env=env)
    python = venv / "bin" / "python"
    packages = [ROOT / "packages" / name for name in ("core", "render", "fonts")]
    install = subprocess.run([UV, "pip", "install", "-q", "--python", python, *packages],
                             capture_output=True, text=True, env=env)
    assert install.returncode == 0, install.stderr[-2000:]
    listed = subprocess.run([UV, "pip", "list", "--python", python], capture_output=True,
                            text=True, env=env)
    run = subprocess.run([python, "-c", SCRIPT], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    # "HI" at x = 2: H's ink spans columns 2..6, I's 9..11 (6 pixels of advance)
    count, left, right = map(int, run.stdout.split())
    ink = sum(GLYPHS[c].count("#") for c in "HI")
    assert (count, left, right) == (ink, 2, 11)
    plugins = subprocess.run([venv / "bin" / "sinewy", "plugins"], capture_output=True,
                             text=True)
    assert plugins.returncode == 0, plugins.stdout + plugins.stderr
    assert "fonts" in plugins.stdout and "sinewy-fonts" in plugins.stdout
    assert "sinewy-fonts" in listed.stdout
    assert "sinewy-input" not in listed.stdout  # alone: only what fonts needs
