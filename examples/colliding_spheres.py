"""colliding_spheres: collision and text together, a 3D scene with a 2D HUD on top.

    sinewy run examples/colliding_spheres.py --headless --frames 120 --record build/spheres.png
    sinewy run examples/colliding_spheres.py                  # in a window (needs a display)

Balls bounce inside a box above a floor. Each has a ``Collider`` (its radius comes from its
model's bounding sphere); the collision plugin finds the touching pairs every frame, and a ball
turns red while it touches another. The debug draw rings every sphere (red while touching), and
a HUD drawn with the fonts plugin counts the contacts from the enter / exit events.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import esper
import numpy as np
from sinewy.collision import Collider, CollisionDebug, CollisionEnter, CollisionExit, Collisions
from sinewy.core.app import App, Stage, Window
from sinewy.fonts import Text
from sinewy.render import (
    Camera2D,
    Camera3D,
    GameObject,
    GraphicsObject,
    Material,
    Model,
    spawn_camera,
)

BALLS = 14
BOX = np.array([3.2, 1.6, 2.0], np.float32)  # half extents of the space the balls fly in
CALM = Material(color=(0.35, 0.55, 0.9))
TOUCHING = Material(color=(0.95, 0.25, 0.2))


@dataclass
class Balls:
    """The scene's state: each ball's object and velocity, and the contacts seen so far."""

    objects: list[GameObject]
    velocity: np.ndarray
    touching: set[int] = field(default_factory=set)
    contacts: int = 0
    hud: Text = field(default_factory=lambda: Text("", anchor="top", scale=2))


def setup(app: App) -> None:
    """Spawn the box of balls, the cameras and the HUD, and add the systems."""
    spawn_camera(app, Camera3D(clear_color=(0.06, 0.07, 0.1, 1.0)),
                 position=(0.0, 4.5, 8.5), target=(0.0, 0.0, 0.0))
    GameObject(app, Model.plane(9.0), Material(color=(0.4, 0.42, 0.38)), position=(0, -2.1, 0))
    rng = np.random.default_rng(7)
    model = Model.sphere()
    objects = []
    for _ in range(BALLS):
        ball = GameObject(app, model, CALM, position=rng.uniform(-BOX, BOX), scale=0.9)
        with app.use_world():
            esper.add_component(ball.entity, Collider())
        objects.append(ball)
    balls = Balls(objects, rng.uniform(-2.5, 2.5, (BALLS, 3)).astype(np.float32))
    app.insert_resource(balls)
    app.spawn(Camera2D(clear_color=None, order=1))
    app.spawn(balls.hud)
    app.add_system(move, Stage.UPDATE)
    app.add_system(show_contacts, Stage.ANIMATION)
    app.add_system(start, Stage.STARTUP)


def start(app: App) -> None:
    """STARTUP (plugins are built): the HUD at the top left, the debug rings on."""
    app.resource(Balls).hud.position = (8, app.resource(Window).height - 8)
    app.resource(CollisionDebug).enabled = True


def move(app: App) -> None:
    """UPDATE: fly each ball, bouncing off the walls of the box."""
    balls = app.resource(Balls)
    dt = np.float32(app.time.fixed_dt)
    for ball, velocity in zip(balls.objects, balls.velocity, strict=True):
        position = ball.transform.position + velocity * dt
        out = np.abs(position) > BOX
        velocity[out] = -np.sign(position[out]) * np.abs(velocity[out])
        ball.transform.position = np.clip(position, -BOX, BOX)


def show_contacts(app: App) -> None:
    """ANIMATION (after COLLISION): red while touching, and the HUD's contact count."""
    balls = app.resource(Balls)
    balls.contacts += len(app.read(CollisionEnter))
    app.read(CollisionExit)
    collisions = app.resource(Collisions)
    touching = {ball.entity for ball in balls.objects if len(collisions.overlapping(ball.entity))}
    with app.use_world():
        for ball in balls.objects:
            if (ball.entity in touching) != (ball.entity in balls.touching):
                ball.graphics = GraphicsObject(ball.graphics.model,
                                               TOUCHING if ball.entity in touching else CALM)
                esper.add_component(ball.entity, ball.graphics)
    balls.touching = touching
    balls.hud.text = (f"TOUCHING {len(touching):2d} OF {BALLS}\n"
                      f"CONTACTS {balls.contacts:4d}  FRAME {app.time.frame}")
