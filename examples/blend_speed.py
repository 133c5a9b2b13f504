"""blend_speed: RobotExpressive blending Idle -> Walking -> Running by its speed, the feet in
phase (a 1D blend space whose clips share one phase).

    sinewy run examples/blend_speed.py --headless --frames 175 --size 320x240 --record out.gif

The robot (../shared/assets/gltf/threejs/RobotExpressive.glb, CC0, converted once into the
viewer's cache as ``sinewy view`` does) plays a ``BlendSpace1D`` of its Idle, Walking and
Running clips over a ``speed`` parameter that ramps from 0 up to 3 and back; the bars at the
bottom left are the three clips' weights. The clips of a blend space are one sync group: they
move by one phase step, so a walk and a run of different lengths keep their feet together.
With ``SINEWY_EXAMPLE_TRACE=1`` each frame prints ``trace: frame speed weights... phases...``
(tests/examples/test_anim_gifs.py).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from sinewy.anim import spawn_asset
from sinewy.anim.clips import find_clip
from sinewy.anim.graph import BlendSpace1D, Graph
from sinewy.anim.player import GraphPlayer
from sinewy.anim.viewer import snw_for
from sinewy.core.app import App, Stage
from sinewy.render import Camera2D, Camera3D, GameObject, Material, Model, spawn_camera
from sinewy.render.material import Texture
from sinewy.render.sprites import Sprite, SpriteSheet

ROBOT = Path(__file__).resolve().parents[2] / "shared/assets/gltf/threejs/RobotExpressive.glb"
POINTS = [(0.0, "Idle"), (1.2, "Walking"), (3.0, "Running")]  # (speed, clip)
COLORS = [(0.7, 0.7, 0.75, 0.9), (0.3, 0.85, 0.4, 0.9), (0.95, 0.55, 0.2, 0.9)]
FPS = 25  # recorded GIFs at 4 cs a frame stay small


def speed_at(seconds: float) -> float:
    """The speed parameter over time: 0.6 s standing, up to 3 in 3 s, 1 s running, back down
    in 2.4 s."""
    rise, top, fall = (0.6, 3.6), (3.6, 4.6), (4.6, 7.0)
    if seconds < rise[0]:
        return 0.0
    if seconds < rise[1]:
        return 3.0 * (seconds - rise[0]) / (rise[1] - rise[0])
    if seconds < top[1]:
        return 3.0
    return max(0.0, 3.0 * (fall[1] - seconds) / (fall[1] - fall[0]))


def setup(app: App) -> None:
    """The robot, its blend space, the weight bars and the system that drives the speed."""
    app.time.fixed_dt = 1 / FPS
    spawn_camera(app, Camera3D(clear_color=(0.13, 0.15, 0.2, 1.0), far=100.0),
                 position=(7.5, 3.0, 4.0), target=(0.0, 1.9, 0.0))
    GameObject(app, Model.plane(40.0), Material(color=(0.42, 0.44, 0.4)))
    robot = spawn_asset(app, snw_for(ROBOT))
    graph = Graph(BlendSpace1D("speed", POINTS), parameters={"speed": 0.0})
    player = GraphPlayer.in_app(app, graph, [robot])
    durations = np.array([find_clip(robot.loaded.asset.clips, name).duration
                          for _, name in POINTS])
    app.spawn(Camera2D(clear_color=None, order=1))
    bars = [Sprite(SpriteSheet(Texture.solid()), position=(0, 0), scale=(1, 8), color=c)
            for c in COLORS]
    for bar in bars:
        app.spawn(bar)
    trace = bool(os.environ.get("SINEWY_EXAMPLE_TRACE"))
    clock = {"t": 0.0}

    def drive(app: App) -> None:
        """UPDATE: the speed parameter follows ``speed_at``."""
        clock["t"] += app.time.fixed_dt
        player.set("speed", speed_at(clock["t"]))

    def show(app: App) -> None:
        """ANIMATION (after the pose): the bars are the clips' weights."""
        weights = player.clip_weights()[0]
        for index, (bar, w) in enumerate(zip(bars, weights, strict=True)):
            width = max(1.0, 90.0 * w)
            bar.scale = (width, 8)
            bar.position = (12 + width / 2, 14 + 12 * index)
        if trace:
            phases = player.times[0] / durations
            print("trace:", app.time.frame, f"{player.parameters['speed'][0]:.6f}",
                  *(f"{v:.6f}" for v in (*weights, *phases)))

    def report(app: App) -> None:
        """SHUTDOWN: what ran."""
        print(f"blend_speed: {app.time.frame} frames, speed "
              f"{player.parameters['speed'][0]:.2f}, weights "
              f"{' '.join(f'{w:.2f}' for w in player.clip_weights()[0])}")

    app.add_system(drive, Stage.UPDATE)
    app.add_system(show, Stage.ANIMATION)
    app.add_system(report, Stage.SHUTDOWN)
