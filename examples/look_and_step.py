"""look_and_step: a character looking at a moving ball, with two-bone IK planting a foot on a
step, over its idle clip.

    sinewy-fbx convert ../shared/assets/fbx/mixamo/Idle.fbx -o build/idle.snw
    sinewy run examples/look_and_step.py --headless --frames 90 --record build/look.gif

The character (``SINEWY_CHARACTER`` names another .snw with Mixamo node names) plays its first
clip; an ``AimIK`` pass turns its neck and head towards the ball circling in front of it, and a
``TwoBoneIK`` pass lifts its left foot onto the step, the knee bending forward. Both are passes
of the App's pose batch, after sampling and before skinning.
"""

from __future__ import annotations

import math
import os

import numpy as np
from sinewy.anim import PoseBatch, spawn_asset
from sinewy.anim.ik import AimIK, TwoBoneIK
from sinewy.core.app import App, Stage
from sinewy.render import Camera3D, GameObject, Material, Model, spawn_camera

CHARACTER = os.environ.get("SINEWY_CHARACTER", "../build/idle.snw")
RIG = "mixamorig:"
STEP = np.array([0.16, 0.2, 0.32])  # where the left foot goes (model space, metres)


def ball_at(seconds: float) -> np.ndarray:
    """The ball's place: a circle in front of the character at about head height."""
    angle = 1.6 * seconds
    return np.array([0.6 * math.sin(angle), 1.5 + 0.25 * math.sin(2 * angle), 0.9])


def setup(app: App) -> None:
    """The scene, the IK passes and the system that moves the ball and the look target."""
    spawn_camera(app, Camera3D(clear_color=(0.12, 0.14, 0.2, 1.0), far=100.0),
                 position=(2.0, 1.1, 1.4), target=(0.0, 0.8, 0.25))
    GameObject(app, Model.plane(50.0), Material(color=(0.4, 0.42, 0.38)))
    GameObject(app, Model.cube(1.0), Material(color=(0.55, 0.45, 0.35)),
               position=(STEP[0], STEP[1] / 2, STEP[2]), scale=(0.16, STEP[1], 0.26))
    ball = GameObject(app, Model.sphere(0.06), Material(color=(0.9, 0.3, 0.2)))
    hero = spawn_asset(app, CHARACTER, clip=0)
    app.build()  # the App's PoseBatch, which the passes join
    batch = app.resource(PoseBatch)
    look = AimIK([hero.animator], [f"{RIG}Neck", f"{RIG}Head"], axis=(0, 0, 1),
                 shares=(0.4, 0.6), limit=1.3, batch=batch)
    foot = TwoBoneIK([hero.animator], f"{RIG}LeftUpLeg", f"{RIG}LeftLeg", f"{RIG}LeftFoot",
                     soft=0.02, batch=batch)
    foot.target[:] = STEP + np.array([0, 0.07, 0])  # the ankle above the step's top
    foot.pole[:] = [0.1, 0.6, 1.5]  # knee forward
    clock = {"t": 0.0}

    def follow(app: App) -> None:
        """UPDATE: the ball circles; the head looks at it (model space: the hero stands at
        the origin unturned)."""
        clock["t"] += app.time.fixed_dt
        place = ball_at(clock["t"])
        ball.transform.position = place
        look.target[:] = place

    def report(app: App) -> None:
        """SHUTDOWN: where the foot and the gaze ended."""
        world = hero.animator.world
        names = list(hero.loaded.asset.nodes.names)
        ankle = world[names.index(f"{RIG}LeftFoot"), :3, 3]
        head = world[names.index(f"{RIG}Head")]
        gaze = head[:3, :3] @ [0, 0, 1.0]
        wanted = look.target[0] - head[:3, 3]
        miss = math.degrees(math.acos(np.clip(gaze @ wanted / np.linalg.norm(gaze) /
                                              np.linalg.norm(wanted), -1, 1)))
        gap = np.linalg.norm(ankle - foot.target[0]) * 1000
        print(f"look_and_step: {app.time.frame} frames, ankle {gap:.2f} mm from its target, "
              f"gaze {miss:.3f} degrees off the ball")

    app.add_system(follow, Stage.UPDATE)
    app.add_system(report, Stage.SHUTDOWN)
