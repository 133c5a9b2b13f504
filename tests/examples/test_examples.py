"""The examples run through the `sinewy` command as a user would run them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")


def run(*args: str) -> str:
    done = subprocess.run([str(SINEWY), "run", *args], capture_output=True, text=True,
                          timeout=240, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_hello_ecs_reports_what_it_did() -> None:
    out = run("examples/hello_ecs.py", "--headless", "--frames", "60")
    assert "1000 entities in a table" in out
    assert "60 frames, 60 fixed steps" in out


def test_orbit_records_a_moving_gif(tmp_path: Path) -> None:
    gif = tmp_path / "orbit.gif"
    out = run("examples/orbit.py", "--headless", "--frames", "30", "--size", "160x120",
              "--record", str(gif))
    assert "orbit: 30 frames" in out
    with Image.open(gif) as image:
        assert image.size == (160, 120)
        frames = []
        for index in (0, image.n_frames - 1):
            image.seek(index)
            frames.append(np.asarray(image.convert("RGB"), np.int16))
    assert np.abs(frames[0] - frames[1]).mean() > 0.5  # the cube turned, the lights pulsed


def test_orbit_steered_by_scripted_input(tmp_path: Path) -> None:
    script = tmp_path / "reverse.jsonl"
    lines = [{"format": "sinewy-input", "version": 1},
             {"frame": 5, "press": "space"}, {"frame": 6, "release": "space"}]
    script.write_text("".join(json.dumps(line) + "\n" for line in lines))
    out = run("examples/orbit.py", "--headless", "--frames", "20", "--size", "64x48",
              "--input-script", str(script))
    assert "speed -1.20 rad/s" in out


def test_orbit_hud_bar_stays_on_a_smaller_frame(tmp_path: Path) -> None:
    still = tmp_path / "orbit.png"
    run("examples/orbit.py", "--headless", "--frames", "3", "--size", "200x150",
        "--record", str(still))
    frame = np.asarray(Image.open(still).convert("RGB"), np.int16)[::-1]  # rows bottom-up
    # the speed bar (1.2 rad/s: 48 px wide, 10 high) ends 24 px from the right edge, at y 24
    bar, ground = frame[20:29, 130:175], frame[40:50, 130:175]
    assert bar.mean() > ground.mean() + 50, (bar.mean(), ground.mean())
