"""examples/walk_level.py runs as a user runs it: headless, recorded to a GIF, and the
character climbs the steps and keeps its feet on the level."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")


def test_walk_level_climbs_the_steps_and_records_a_gif(tmp_path: Path) -> None:
    gif = tmp_path / "walk.gif"
    done = subprocess.run([str(SINEWY), "run", "examples/walk_level.py", "--headless",
                           "--frames", "150", "--size", "96x72", "--record", str(gif)],
                          capture_output=True, text=True, timeout=400, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    found = re.search(r"walk_level: 150 frames, at \((\S+), (\S+), (\S+)\), highest (\S+) m, "
                      r"route point (\d+), jumps \d+, grounded (\w+)", done.stdout)
    assert found, done.stdout
    x, y, z, highest = (float(found.group(i)) for i in range(1, 5))
    # from (-6, 3) east over five 0.2 m steps (the top at 1 m, x -4.3..-1.3), down again to
    # (1, 3), then south towards (1, -1): 10 m at 4 m/s in 150 steps of 1/60 s
    assert 0.97 <= highest <= 1.03
    assert abs(x - 1) < 0.3 and -1.3 < z < 3 and found.group(6) == "True" and abs(y) < 0.03
    with Image.open(gif) as image:
        assert image.size == (96, 72)
        frames = []
        for index in (0, image.n_frames - 1):
            image.seek(index)
            frames.append(np.asarray(image.convert("RGB"), np.int16))
    assert np.abs(frames[0] - frames[1]).max() > 50  # the character moved
