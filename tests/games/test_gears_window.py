"""sinewy gears in a window on a private X server, played with real key presses and mouse
motion (xdotool): the window's input is recorded, and its replay shows the game left the title
and the hero walked."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.gl
ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).parent
SINEWY = Path(sys.executable).with_name("sinewy")
NAME = "sinewy gears"


@pytest.mark.skipif(shutil.which("xvfb-run") is None or shutil.which("xdotool") is None,
                    reason="xvfb-run or xdotool is missing (scripts/ensure-system-deps)")
def test_played_in_a_window_with_real_key_presses(tmp_path: Path) -> None:
    keys = tmp_path / "window.jsonl"
    window = f"xdotool search --name '{NAME}'"
    script = (f"{SINEWY} run games/gears --frames 160 --size 320x240 --record-input {keys} & "
              f"game=$!; {window} --sync >/dev/null; sleep 2; "
              f"{window} windowfocus --sync key Return; sleep 1; "
              f"{window} windowfocus --sync mousemove --window %1 160 120 "
              "mousemove_relative 40 0; "
              f"{window} windowfocus --sync keydown w; sleep 4; "
              f"{window} windowfocus --sync keyup w; wait $game")
    env = {**os.environ, "XDG_CONFIG_HOME": str(tmp_path / "config"),
           "XDG_CACHE_HOME": str(tmp_path / "cache"),
           "GEARS_ENEMIES": "0"}  # a slow window runs several steps a frame: none to lose to
    done = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 800x600x24", "bash", "-c",
                           script], capture_output=True, text=True, timeout=600, cwd=ROOT,
                          env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "160 frames" in done.stdout and "(window)" in done.stdout, done.stdout
    events = [json.loads(line) for line in keys.read_text().splitlines()[1:]]
    pressed = {event.get("press") for event in events}
    assert {"enter", "w"} <= pressed, pressed
    assert any("cursor" in event for event in events), "no mouse motion recorded"
    replay = subprocess.run([sys.executable, str(HERE / "gears_hashes.py"), str(keys)],
                            capture_output=True, text=True, timeout=900, env=env)
    assert replay.returncode == 0, replay.stderr[-3000:]
    played = json.loads(replay.stdout.strip().splitlines()[-1])
    assert played["screen"] == "PLAYING"
    x, _, z = played["feet"]
    assert math.hypot(x - 0.0, z - 9.0) > 1.0, played["feet"]  # W walked the hero
