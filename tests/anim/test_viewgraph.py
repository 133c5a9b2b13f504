"""The viewer's parameter keys, headless with a script of key presses and cursor moves: ] [
move the blend space's speed, L turns the layer on and off, M makes the head follow the
mouse (its axis on the cursor's point within 1e-3 rad); --graph loads a graph file; a bad one
is one line."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rig import make_clip
from sinewy.anim.viewer import Viewer, add_view_command, build_viewer
from sinewy.anim.viewgraph import GraphControls
from sinewy.core.assets import write_asset
from sinewy.core.assets.synthetic import synthetic_asset

pytestmark = pytest.mark.gl
SINEWY = Path(sys.executable).with_name("sinewy")


@pytest.fixture(scope="module")
def snw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("viewgraph") / "hero.snw"
    asset = synthetic_asset(vertices=300, bones=10, keys=600, clips=3, seed=6)
    # clips of rotations (no scale: the synthetic ones scale bones unevenly, which aim's
    # model frames do not model)
    asset.clips[:] = [make_clip(f"clip_{k}", 21 + 6 * k, k)[0] for k in range(3)]
    parents = np.asarray(asset.nodes.parents)
    head = next(i for i in range(len(parents) - 1, 0, -1) if parents[i] > 1)
    asset.nodes.names[parents[head]], asset.nodes.names[head] = "Neck", "Head"
    asset.nodes.names[2] = "Spine" if asset.nodes.names[2] not in ("Neck", "Head") else \
        asset.nodes.names[2]
    write_asset(path, asset)
    return path


def options(*args: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_view_command(parser.add_subparsers())
    return parser.parse_args(["view", *args])


def script(tmp_path: Path, events: list[dict]) -> Path:
    path = tmp_path / "keys.jsonl"
    path.write_text("".join(json.dumps(e) + "\n" for e in
                            [{"format": "sinewy-input", "version": 1}, *events]))
    return path


def tap(key: str, frame: int) -> list[dict]:
    return [{"frame": frame, "press": key}, {"frame": frame + 1, "release": key}]


def test_keys_move_the_speed_toggle_the_layer_and_look_at_the_mouse(snw, tmp_path) -> None:
    events = [*tap("right_bracket", 2), *tap("right_bracket", 4), *tap("left_bracket", 6),
              *tap("l", 8), *tap("m", 10), {"frame": 11, "cursor": [48, 12]}]
    app = build_viewer(options(str(snw), "--blend", "--crowd", "2", "--size", "64x48",
                               "--input-script", str(script(tmp_path, events)), "--headless"))
    viewer, controls = app.resource(Viewer), app.resource(GraphControls)
    controls.look.limit = np.pi  # the random rig's head faces anywhere (limits: test_ik.py)
    player = controls.player
    for _ in range(16):
        before = player.animators[0].world.copy()
        app.update()
    np.testing.assert_allclose(player.parameters["speed"], [0.25, 0.25])
    np.testing.assert_allclose(player.parameters["layer"], [1.0, 1.0])
    assert viewer.log[-4:] == ["speed parameter 0.50", "speed parameter 0.25", "layer on",
                               "look-at on"]
    # the blend space picked clips 0 and 1 (3/4 and 1/4) for each instance
    assert player._clips[0].duration > 0 and player._weight[0, :3] @ [1, 1, 1] == 1.0
    np.testing.assert_allclose(player._weight[0, :3], [0.75, 0.25, 0.0])
    # the head's +z axis points at the cursor's point (window 48, 12 of 64 x 48)
    head = controls.look.chain[-1]
    world = player.animators[0].world
    u, v = 2 * 48 / 64 - 1, 1 - 2 * 12 / 48
    previous = before[head, :3, 3]  # the target was placed from last frame's head
    target = controls.look.target[0]
    np.testing.assert_allclose(target - previous, np.array([u, v, 1.0]) * controls.reach,
                               atol=1e-4)
    axis = world[head, :3, :3] @ [0, 0, 1.0]
    wanted = target - world[head, :3, 3]
    angle = np.arccos(np.clip(axis @ wanted / np.linalg.norm(axis) / np.linalg.norm(wanted),
                              -1, 1))
    assert angle < 1e-3
    app.shutdown()


def test_a_graph_file_and_a_bad_one(snw, tmp_path) -> None:
    good = tmp_path / "hero.graph.toml"
    good.write_text('output = "move"\n[parameters]\nspeed = 1.0\n[nodes.move]\n'
                    'type = "blend1d"\nparameter = "speed"\n'
                    'points = [[0.0, "clip_0"], [2.0, "clip_2"]]\n')
    app = build_viewer(options(str(snw), "--graph", str(good), "--size", "48x36",
                               "--headless"))
    for _ in range(3):
        app.update()
    player = app.resource(GraphControls).player
    np.testing.assert_allclose(player._weight[0, :2], [0.5, 0.5])
    app.shutdown()
    bad = tmp_path / "bad.graph.toml"
    bad.write_text('output = "move"\n[nodes.move]\ntype = "blend9"\n')
    done = subprocess.run([str(SINEWY), "view", str(snw), "--graph", str(bad), "--headless",
                           "--frames", "1"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "nodes.move: type 'blend9'" in done.stderr
