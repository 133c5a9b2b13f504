"""The animation examples recorded for docs/anim.md, run through ``sinewy run`` as their
docstrings say, checked against plain numpy written here: blend_speed's weights follow its speed
and its clips share one phase; robot_states enters each state when its script and the Jump
clip's length say; root_walk's robot travels what its clip's root track travels, along a
straight line, the planted foot still."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from project_paths import SHARED

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")
ROBOT = SHARED / "assets/gltf/threejs/RobotExpressive.glb"
DT = 1 / 25  # the examples' step
pytestmark = pytest.mark.gl


def need(*paths: Path) -> None:
    for path in paths:
        if not path.is_file():
            pytest.skip(f"shared asset {path} not found (../shared beside the project root)")


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The examples' conversion cache (``XDG_CACHE_HOME``), once for the module."""
    return tmp_path_factory.mktemp("cache")


def run(example: str, frames: int, cache: Path, gif: Path) -> tuple[str, np.ndarray]:
    """The example's stdout and its ``trace:`` rows (one per frame)."""
    done = subprocess.run([str(SINEWY), "run", f"examples/{example}.py", "--headless",
                           "--frames", str(frames), "--size", "96x72", "--record", str(gif)],
                          capture_output=True, text=True, timeout=400, cwd=ROOT,
                          env={**os.environ, "XDG_CACHE_HOME": str(cache),
                               "SINEWY_EXAMPLE_TRACE": "1"})
    assert done.returncode == 0, done.stderr
    rows = [line.split()[1:] for line in done.stdout.splitlines() if line.startswith("trace:")]
    return done.stdout, np.array(rows, np.float64) if rows else np.zeros((0, 0))


def moves(gif: Path) -> float:
    """The share of pixels that change between the GIF's second and last frames."""
    with Image.open(gif) as image:
        image.seek(1)
        early = np.asarray(image.convert("RGB"), np.int16)
        image.seek(image.n_frames - 1)
        late = np.asarray(image.convert("RGB"), np.int16)
    return float((np.abs(late - early).max(axis=2) > 16).mean())


def clip_durations(cache: Path, source: Path) -> dict[str, float]:
    from sinewy.core.assets import load_asset

    (snw,) = (cache / "sinewy" / "view").glob(f"{source.stem}-*.snw")
    return {clip.name: float(clip.duration) for clip in load_asset(snw).clips}


def test_blend_speed_weights_follow_the_speed_and_the_phases_stay_in_sync(cache: Path,
                                                                          tmp_path: Path) -> None:
    need(ROBOT)
    out, rows = run("blend_speed", 110, cache, tmp_path / "blend.gif")
    assert "blend_speed: 110 frames" in out
    assert rows.shape == (110, 8)
    speed, weights, phases = rows[:, 1], rows[:, 2:5], rows[:, 5:8]
    points = [0.0, 1.2, 3.0]  # Idle, Walking, Running
    wanted = np.stack([np.interp(speed, points, np.eye(3)[k]) for k in range(3)], axis=1)
    np.testing.assert_allclose(weights, wanted, atol=2e-6)
    assert speed[0] == 0 and speed.max() == pytest.approx(3.0)  # idle, walk and run each shown
    assert wanted.max(axis=0).min() == pytest.approx(1.0)
    assert np.ptp(phases, axis=1).max() < 2e-6  # one phase for the three clips
    length = clip_durations(cache, ROBOT)
    rates = np.array([1 / length[name] for name in ("Idle", "Walking", "Running")])
    step = np.mod(np.diff(phases[:, 0]), 1.0)
    np.testing.assert_allclose(step, DT * (weights[1:] @ rates), atol=5e-6)
    assert moves(tmp_path / "blend.gif") > 0.002


def test_robot_states_enter_each_state_when_the_script_says(cache: Path, tmp_path: Path) -> None:
    need(ROBOT)
    out, _ = run("robot_states", 200, cache, tmp_path / "states.gif")
    entered = [(name, float(t)) for name, t in
               re.findall(r"robot_states: state (\w+) at ([\d.]+) s", out)]
    jump = clip_durations(cache, ROBOT)["Jump"]
    # the script: walk at 0.8 s, run at 3.2, jump at 4.4 (back to running at the clip's end),
    # stop at 5.8 (walking, then idle once the 0.3 s crossfade is over)
    wanted = [("Idle", 0.0), ("Walking", 0.8), ("Running", 3.2), ("Jump", 4.4),
              ("Running", 4.4 + jump), ("Walking", 5.8), ("Idle", 5.8 + 0.3)]
    assert [name for name, _ in entered] == [name for name, _ in wanted]
    for (_, got), (_, at) in zip(entered, wanted, strict=True):
        assert at - 1e-6 <= got <= at + DT + 1e-6  # within the step that follows
    assert "waving 1.00, face 0.00 0.00 1.00" in out  # waving, sad, at the end
    assert moves(tmp_path / "states.gif") > 0.002


def root_track(clip, nodes, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The clip's translation keys (frames, values) of node ``name`` and the node's parent's
    rest matrix, from the decoded arrays in plain numpy."""
    node = list(nodes.names).index(name)
    tracks = clip.tracks
    (k,) = [k for k in range(len(tracks)) if tracks.nodes[k] == node and
            tracks.track_channel[k] == 0]
    rows = slice(int(tracks.start[k]), int(tracks.end[k]))
    chain, parent_node = [], int(nodes.parents[node])
    while parent_node >= 0:
        chain.append(parent_node)
        parent_node = int(nodes.parents[parent_node])
    parent = np.eye(4)
    for i in reversed(chain):
        x, y, z, w = np.asarray(nodes.rotation[i], np.float64)
        m = np.eye(4)
        m[:3, :3] = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                              [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                              [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        m[:3, :3] *= np.asarray(nodes.scale[i], np.float64)[None, :]
        m[:3, 3] = nodes.translation[i]
        parent = parent @ m
    return tracks.frames[rows], tracks.values[rows, :3].astype(np.float64), parent


def test_root_walk_travels_its_clip_root_track_along_a_straight_line(
        cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    need(ROBOT)
    frames = 100
    out, rows = run("root_walk", frames, cache, tmp_path / "walk.gif")
    assert rows.shape == (frames, 8)
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    spec = importlib.util.spec_from_file_location("root_walk", ROOT / "examples/root_walk.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    from sinewy.anim.clips import find_clip
    from sinewy.anim.viewer import snw_for
    from sinewy.core.assets import load_asset

    asset = load_asset(snw_for(ROBOT))
    clip = example.with_travel(find_clip(asset.clips, "Walking"), asset.nodes)
    keys, values, parent = root_track(clip, asset.nodes, example.ROOT)
    model = values @ parent[:3, :3].T + parent[:3, 3]  # the root in model space at each key
    rate, duration = clip.sample_rate, clip.duration

    def root_at(t: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(t * rate, keys, model[:, a]) for a in (0, 2)], axis=1)

    loop = root_at(np.array([duration]))[0] - root_at(np.array([0.0]))[0]
    assert loop[1] > 2.0 and abs(loop[0]) < 1e-3  # a stride per loop, straight along +z
    times = rows[:, 1]
    loops = np.concatenate([[0], np.cumsum(np.diff(times) < 0)])  # a wrap each time t drops
    travelled = loops[:, None] * loop + root_at(times) - root_at(np.zeros(1))
    wanted = travelled + np.array([0.0, example.START_Z])
    place = rows[:, [2, 3]]
    assert np.abs(place - wanted).max() < 1e-3  # within 1 mm of the root track's travel
    assert np.abs(place[:, 0]).max() < 1e-3  # a straight line
    assert (np.diff(place[:, 1]) >= -1e-6).all()  # never a step back
    assert (place[-1, 1] - example.START_Z) / (frames * DT) > 1.0  # m/s: it walked forward
    assert f"root_walk: {frames} frames, walked {place[-1, 1] - example.START_Z:.3f} m" in out
    feet = rows[:, 4:8].reshape(frames, 2, 2)
    body = np.linalg.norm(np.diff(place, axis=0), axis=1)
    planted = np.linalg.norm(np.diff(feet, axis=0), axis=2).min(axis=1)
    assert np.median(planted / np.maximum(body, 1e-9)) < 0.02  # the foot on the ground stays
    assert moves(tmp_path / "walk.gif") > 0.002
