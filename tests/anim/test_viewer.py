"""``sinewy view``: headless recordings, keys that switch clips with a crossfade, change the
speed and show the bones, a crowd at its own clip times, an .fbx converted once into a cache,
and one-line errors."""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from sinewy.anim.viewer import Viewer, add_view_command, build_viewer
from sinewy.core.assets import write_asset
from sinewy.core.assets.synthetic import synthetic_asset

pytestmark = pytest.mark.gl
SINEWY = Path(sys.executable).with_name("sinewy")


@pytest.fixture(scope="module")
def snw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("view") / "hero.snw"
    asset = synthetic_asset(vertices=400, bones=10, keys=600, clips=2, seed=6)
    asset.clips[0].name, asset.clips[1].name = "Armature|Walk", "Armature|Wave"
    write_asset(path, asset)
    return path


def options(*args: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_view_command(parser.add_subparsers())
    return parser.parse_args(["view", *args])


def test_a_recorded_crowd(snw: Path, tmp_path: Path) -> None:
    gif = tmp_path / "crowd.gif"
    done = subprocess.run([str(SINEWY), "view", str(snw), "--crowd", "4", "--cycle", "0.3",
                           "--frames", "24", "--size", "160x120", "--record", str(gif)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "4 instance(s); clips: 1 Armature|Walk (" in done.stdout
    assert "3 rest pose" in done.stdout and "view: clip 2: Armature|Wave" in done.stdout
    assert re.search(r"^view: 24 frames in [\d.]+ s: [\d.]+ FPS \(headless\)$", done.stdout,
                     re.MULTILINE), done.stdout
    with Image.open(gif) as image:
        assert image.size == (160, 120) and image.n_frames > 10
        frames = []
        for index in range(image.n_frames):
            image.seek(index)
            frames.append(np.asarray(image.convert("RGB"), np.int16))
    changed = [(np.abs(frame - frames[0]).max(axis=2) > 16).mean() for frame in frames[1:]]
    # the characters move (small: the view frames every pose of the synthetic clips)
    assert max(changed) > 0.001, max(changed)


def test_keys_crossfade_change_speed_and_show_bones(snw: Path, tmp_path: Path) -> None:
    script = tmp_path / "keys.jsonl"
    events = [{"format": "sinewy-input", "version": 1},
              {"frame": 3, "press": "2"}, {"frame": 4, "release": "2"},
              {"frame": 12, "press": "equal"}, {"frame": 13, "release": "equal"},
              {"frame": 14, "press": "b"}, {"frame": 15, "release": "b"},
              {"frame": 16, "press": "n"}, {"frame": 17, "release": "n"}]
    script.write_text("".join(json.dumps(e) + "\n" for e in events))
    app = build_viewer(options(str(snw), "--crowd", "3", "--size", "64x48", "--crossfade",
                               "0.2", "--input-script", str(script), "--headless"))
    viewer = app.resource(Viewer)
    wave = viewer.entries[1][1]
    for frame in range(20):
        app.update()
        animator = viewer.instances[0].animator
        if frame == 5:  # two frames into the 0.2 s fade to clip 2
            assert animator.fading and animator.clip is wave
            start = [i.animator.time for i in viewer.instances]
            assert len(set(np.round(start, 6))) == 3  # each at its own clip time
        if frame == 11:
            assert not animator.fading
    assert viewer.log[-3:] == ["speed 1.25", "bones on", "clip 3: rest pose"]
    assert viewer.log[-4].startswith("clip 2: Armature|Wave")
    assert all(i.animator.speed == 1.25 for i in viewer.instances)
    segments = viewer.overlay.segments()
    nodes = viewer.instances[0].loaded.asset.nodes
    bones = int((np.asarray(nodes.is_bone) & (np.asarray(nodes.parents) >= 0)).sum())
    assert segments.shape == (2 * bones * 3, 3)
    np.testing.assert_allclose(segments[1], (viewer.instances[0].transform.world
                                             @ viewer.instances[0].animator.world)[
        np.flatnonzero(np.asarray(nodes.is_bone) & (np.asarray(nodes.parents) >= 0))[0], :3, 3],
        atol=1e-5)
    app.shutdown()


def test_an_fbx_is_converted_once_into_the_cache(fbx_dir: Path, tmp_path: Path) -> None:
    fbx = fbx_dir / "ufbx" / "blender_279_sausage_7400_binary.fbx"
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin"}
    runs = [subprocess.run([str(SINEWY), "view", str(fbx), "--frames", "2", "--size", "48x36",
                            "--record", str(tmp_path / "s.png")], capture_output=True, text=True,
                           timeout=300, env=env) for _ in range(2)]
    assert all(run.returncode == 0 for run in runs), runs[0].stderr
    assert "converted" in runs[0].stdout and "converted" not in runs[1].stdout
    assert len(list((tmp_path / "cache" / "sinewy" / "view").glob("*.snw"))) == 1
    assert "Skeleton|Spin" in runs[0].stdout


@pytest.mark.parametrize(("args", "message"), [
    (["missing.snw"], "missing.snw: no such file"),
    (["{snw}", "--clip", "jump"], "no clip matches 'jump'"),
    (["{snw}", "--size", "big"], "--size 'big': expected WIDTHxHEIGHT"),
    (["{bad}"], "bad.snw"),
])
def test_bad_input_is_one_line(snw: Path, tmp_path: Path, args: list[str], message: str) -> None:
    bad = tmp_path / "bad.snw"
    bad.write_bytes(b"not a snw file" * 10)
    args = [a.format(snw=snw, bad=bad) for a in args]
    done = subprocess.run([str(SINEWY), "view", *args, "--headless", "--frames", "1"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr


@pytest.mark.parametrize(("args", "message"), [
    (["--crossfade", "nan"], "argument --crossfade: expected a finite number, got 'nan'"),
    (["--crossfade", "-5"], "argument --crossfade: expected seconds >= 0, got '-5'"),
    (["--cycle", "inf"], "argument --cycle: expected a finite number, got 'inf'"),
    (["--speed", "nan"], "argument --speed: expected a finite number, got 'nan'"),
    (["--speed", "fast"], "argument --speed: expected a finite number, got 'fast'"),
])
def test_bad_numbers_are_refused_at_the_boundary(snw: Path, capsys, args, message) -> None:
    """They failed mid-run with a traceback (a crossfade of NaN at the first switch) or were
    taken silently (a speed of NaN hid the character)."""
    with pytest.raises(SystemExit) as exit_:
        options(str(snw), *args)
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert options(str(snw), "--speed", "-0.5", "--crossfade", "0").speed == -0.5
