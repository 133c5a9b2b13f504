"""examples/look_and_step.py through ``sinewy run``, as its docstring says: the Mixamo idle
character's head follows the ball (within 0.01 degree) and its left ankle stays on its target
above the step (within 0.1 mm) over the frames, recorded to a GIF that moves."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")
pytestmark = pytest.mark.gl


def test_the_head_follows_the_ball_and_the_foot_is_on_the_step(fbx_dir: Path,
                                                                tmp_path: Path) -> None:
    from sinewy.fbx.convert import convert_file

    idle = fbx_dir / "mixamo" / "Idle.fbx"
    if not idle.is_file():
        pytest.skip(f"{idle} not found")
    snw = tmp_path / "idle.snw"
    convert_file(idle, snw)
    gif = tmp_path / "look.gif"
    done = subprocess.run([str(SINEWY), "run", "examples/look_and_step.py", "--headless",
                           "--frames", "40", "--size", "120x90", "--record", str(gif)],
                          capture_output=True, text=True, timeout=240, cwd=ROOT,
                          env={**os.environ, "SINEWY_CHARACTER": str(snw)})
    assert done.returncode == 0, done.stderr
    found = re.search(r"look_and_step: 40 frames, ankle ([\d.]+) mm from its target, gaze "
                      r"([\d.]+) degrees off the ball", done.stdout)
    assert found, done.stdout
    assert float(found[1]) < 0.1 and float(found[2]) < 0.01
    with Image.open(gif) as image:
        image.seek(5)
        early = np.asarray(image.convert("RGB"), np.int16)
        image.seek(image.n_frames - 1)
        late = np.asarray(image.convert("RGB"), np.int16)
    assert (np.abs(late - early).max(axis=2) > 16).mean() > 0.002  # the ball and head move
