"""examples/character.py through ``sinewy run``, as its docstring says to run it: a converted
character spawned twice, crossfading between its clips; a missing asset is a one-line error."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")


def run(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(SINEWY), "run", "examples/character.py", *args],
                          capture_output=True, text=True, timeout=240, cwd=ROOT,
                          env={**os.environ, **env})


@pytest.fixture(scope="module")
def kenney(fbx_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    from sinewy.fbx.convert import convert_file

    out = tmp_path_factory.mktemp("character") / "kenney.snw"
    convert_file(fbx_dir / "ufbx" / "maya_kenney_character_7700_binary.fbx", out)
    return out


def test_character_crossfades_and_is_recorded(kenney: Path, tmp_path: Path) -> None:
    gif = tmp_path / "character.gif"
    done = run({"SINEWY_CHARACTER": str(kenney)}, "--headless", "--frames", "100",
               "--size", "160x120", "--record", str(gif))
    assert done.returncode == 0, done.stderr
    assert "character: 100 frames, 1 clip switches, hero playing the rest pose" in done.stdout
    with Image.open(gif) as image:
        frames = []
        for index in range(image.n_frames):
            image.seek(index)
            frames.append(np.asarray(image.convert("RGB"), np.int16))
    sky = frames[0][2, 2]
    drawn = np.abs(frames[0] - sky).max(axis=2) > 20
    assert drawn[:60].mean() > 0.05  # the characters stand above the horizon line
    moved = [np.abs(b - a).mean() for a, b in itertools.pairwise(frames)]
    assert np.mean(moved) > 0.2  # they move frame to frame


def test_a_missing_character_is_a_one_line_error(tmp_path: Path) -> None:
    done = run({"SINEWY_CHARACTER": "nowhere/hero.snw"}, "--headless", "--frames", "1")
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1, done.stderr
    assert "asset 'nowhere/hero.snw' not found; looked for " in done.stderr
    assert str(ROOT / "examples" / "nowhere" / "hero.snw") in done.stderr
