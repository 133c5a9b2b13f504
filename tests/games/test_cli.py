"""sinewy invaders run as a user runs it: ``sinewy run games/invaders`` headless with the
computer player (a GIF and the score line), with keys rebound in a file, and in a window on a
private X server, played with real key presses."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

pytestmark = pytest.mark.gl
ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")
LINE = re.compile(r"invaders: score (\d+), hi-score (\d+), wave (\d+), lives (\d+), (\d+) frames "
                  r"in [\d.]+ s: ([\d.]+) FPS \((headless|window)\)")


def sinewy(*args: str, hiscore: Path, env: dict | None = None, timeout: int = 300
           ) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [str(SINEWY), "run", "games/invaders", *args], capture_output=True, text=True,
        timeout=timeout, cwd=ROOT,
        env={**os.environ, **(env or {}), "INVADERS_HISCORE": str(hiscore),
             "XDG_CONFIG_HOME": str(hiscore.parent / "config")})
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def alien_pixels(image: np.ndarray) -> int:
    """Pixels of the jellies' magenta and the bats' cyan in the fleet's part of the field."""
    field = image[40:150].astype(int)  # rows top first: below the HUD, above the shields
    r, g, b = field[..., 0], field[..., 1], field[..., 2]
    return int(((r > 200) & (g < 140) & (b > 180)).sum() + ((r < 140) & (g > 180) &
                                                            (b > 200)).sum())


def test_the_computer_player_plays_and_the_run_reports(headless, tmp_path: Path) -> None:
    gif = tmp_path / "invaders.gif"
    done = sinewy("--headless", "--frames", "360", "--size", "224x256", "--record", str(gif),
                  hiscore=tmp_path / "hiscore.json")
    match = LINE.search(done.stdout)
    assert match, done.stdout
    score, hi, wave, lives, frames, fps, mode = match.groups()
    assert int(score) > 0 and hi == score and (wave, lives, frames, mode) == (
        "1", "3", "360", "headless")
    assert float(fps) > 0
    with Image.open(gif) as image:
        assert image.size == (224, 256)
        image.seek(0)
        title = np.asarray(image.convert("RGB"))
        image.seek(image.n_frames - 1)
        last = np.asarray(image.convert("RGB"))
    assert alien_pixels(title) < 150  # the title: a few aliens in the points table
    assert alien_pixels(last) > 1000  # the fleet: 22 jellies and bats at most, minus the hit
    assert (tmp_path / "hiscore.json").exists()


def test_keys_rebound_in_a_file(headless, tmp_path: Path) -> None:
    keys = tmp_path / "keys.toml"
    keys.write_text('[actions]\nfire = ["x"]\n')
    still = tmp_path / "last.png"
    for key, playing in (("x", True), ("space", False)):
        script = tmp_path / f"{key}.jsonl"
        script.write_text('{"format": "sinewy-input", "version": 1}\n'
                          f'{{"frame": 5, "press": "{key}"}}\n{{"frame": 6, "release": "{key}"}}\n')
        sinewy("--headless", "--frames", "40", "--size", "224x256", "--record", str(still),
               "--input-actions", str(keys), "--input-script", str(script),
               hiscore=tmp_path / "hiscore.json")
        with Image.open(still) as image:
            assert (alien_pixels(np.asarray(image.convert("RGB"))) > 1000) is playing, key


@pytest.mark.skipif(shutil.which("xvfb-run") is None or shutil.which("xdotool") is None,
                    reason="xvfb-run or xdotool is missing (scripts/ensure-system-deps)")
def test_played_in_a_window_with_real_key_presses(tmp_path: Path) -> None:
    gif = tmp_path / "window.gif"
    script = (f"{SINEWY} run games/invaders --frames 300 --size 224x256 --record {gif} & "
              "game=$!; xdotool search --sync --name 'sinewy invaders' >/dev/null; "
              "for i in 1 2 3 4 5 6; do sleep 0.5; "
              "xdotool search --name 'sinewy invaders' windowfocus --sync key space; done; "
              "wait $game")
    done = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 800x600x24", "bash", "-c",
                           script], capture_output=True, text=True, timeout=300, cwd=ROOT,
                          env={**os.environ, "INVADERS_HISCORE": str(tmp_path / "hs.json"),
                               "XDG_CONFIG_HOME": str(tmp_path / "config")})
    assert done.returncode == 0, done.stderr[-3000:]
    match = LINE.search(done.stdout)
    assert match and match.group(7) == "window" and match.group(5) == "300", done.stdout
    with Image.open(gif) as image:
        assert image.size == (224, 256)
        fleet = []
        for index in range(image.n_frames):
            image.seek(index)
            fleet.append(alien_pixels(np.asarray(image.convert("RGB"))))
    assert fleet[0] < 150 and max(fleet) > 1000, "space pressed in the window started a game"
