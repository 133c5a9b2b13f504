"""orbit: a small rendered scene, 3D with a 2D HUD on top.

    sinewy run examples/orbit.py --headless --frames 120 --record build/orbit.gif
    sinewy run examples/orbit.py                      # in a window (needs a display)

A lit cube turns above a ground plane, carrying two moons (children in the transform tree, so
they orbit with it); an orthographic HUD camera draws a row of sprite-sheet "lights" that pulse
and a bar that shows the spin speed. With the input plugin installed, left / right change the
speed and space reverses it (scripted or replayed input works headless too).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from sinewy.core.app import App, Stage, Window
from sinewy.core.math import quat_from_axis_angle
from sinewy.render.camera import Camera2D, Camera3D, spawn_camera
from sinewy.render.graphics import GameObject
from sinewy.render.material import Material, Texture
from sinewy.render.model import Model
from sinewy.render.sprites import Sprite, SpriteSheet

Y_AXIS = np.array([0.0, 1.0, 0.0], np.float32)
LIGHTS = 8
COLORS = [(255, 80, 80), (80, 255, 80), (80, 120, 255), (255, 230, 80)]


@dataclass
class Spin:
    """The scene's state: the cube's angle and angular speed (rad/s)."""

    angle: float = 0.0
    speed: float = 1.2


def light_sheet(cell: int = 16) -> SpriteSheet:
    """Four coloured discs on a transparent background, one frame each."""
    pixels = np.zeros((cell, cell * len(COLORS), 4), np.uint8)
    yy, xx = np.mgrid[0:cell, 0:cell] + 0.5
    disc = (yy - cell / 2) ** 2 + (xx - cell / 2) ** 2 <= (cell / 2 - 1) ** 2
    for index, color in enumerate(COLORS):
        pixels[:, index * cell:(index + 1) * cell][disc] = (*color, 255)
    return SpriteSheet(Texture(pixels, filter="nearest"), len(COLORS), 1)


def setup(app: App) -> None:
    """Spawn the scene and add its systems."""
    spawn_camera(app, Camera3D(clear_color=(0.06, 0.08, 0.14, 1.0)),
                 position=(3.5, 2.8, 5.5), target=(0.0, 0.2, 0.0))
    GameObject(app, Model.plane(10.0), Material(color=(0.45, 0.47, 0.42)), position=(0, -0.9, 0))
    cube = GameObject(app, Model.cube(), Material(color=(0.9, 0.35, 0.2)))
    for x, color in ((1.6, (0.25, 0.8, 0.35)), (-1.6, (0.3, 0.45, 0.95))):
        GameObject(app, Model.sphere(), Material(color=color), position=(x, 0.3, 0),
                   scale=0.7, parent=cube)

    app.spawn(Camera2D(clear_color=None, order=1))
    sheet = light_sheet()
    lights = [Sprite(sheet, position=(24 + 28 * i, 24), scale=22, frame=i % 4)
              for i in range(LIGHTS)]
    bar = Sprite(SpriteSheet(Texture.solid()), position=(0, 0), scale=(1, 10),
                 color=(1, 1, 1, 0.6))
    for sprite in (*lights, bar):
        app.spawn(sprite)
    spin = Spin()
    app.insert_resource(spin)
    actions = None

    def bind(app: App) -> None:
        """STARTUP: this scene's key bindings, when the input plugin is there."""
        nonlocal actions
        actions = _bind_actions(app)

    def steer(app: App) -> None:
        """UPDATE: input changes the speed; the cube turns by it."""
        if actions is not None:
            spin.speed += 0.05 * actions.axis("slower", "faster")
            if actions.step_pressed("reverse"):
                spin.speed = -spin.speed
        spin.angle += spin.speed * app.time.fixed_dt
        cube.transform.rotation = quat_from_axis_angle(Y_AXIS, np.float32(spin.angle))

    def hud(app: App) -> None:
        """ANIMATION: the lights pulse in a travelling wave; the bar's width is the speed."""
        t = app.time.elapsed
        for i, light in enumerate(lights):
            light.scale = 16 + 8 * np.sin(3 * t - 0.6 * i)
        width = 40 * abs(spin.speed)
        bar.scale = (width, 10)
        bar.position = (app.resource(Window).width - 24 - width / 2, 24)  # 24 px from the right

    def report(app: App) -> None:
        """SHUTDOWN: say what ran."""
        print(f"orbit: {app.time.frame} frames, {app.time.step} fixed steps, cube at "
              f"{np.degrees(spin.angle) % 360:.1f} degrees, speed {spin.speed:.2f} rad/s, "
              f"{LIGHTS} HUD lights")

    app.add_system(bind, Stage.STARTUP)
    app.add_system(steer, Stage.UPDATE)
    app.add_system(hud, Stage.ANIMATION)
    app.add_system(report, Stage.SHUTDOWN)


def _bind_actions(app: App) -> Any:
    """The input plugin's actions with this scene's bindings, or None without sinewy-input."""
    try:
        from sinewy.input.actions import Actions
    except ImportError:
        return None
    if not app.has_resource(Actions):
        return None
    actions = app.resource(Actions)
    actions.bind("slower", "left")
    actions.bind("faster", "right")
    actions.bind("reverse", "space")
    return actions
