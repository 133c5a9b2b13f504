"""The hero: the keys (through the action map) move it relative to the camera, jump and
punch; its animation graph (``hero.graph.toml``) blends Idle, Walk and Run by its speed, jumps
while airborne and punches; its footsteps are the graph's events."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sinewy.anim.player import GraphPlayer
from sinewy.core import App
from sinewy.input import Actions

from .bodies import Bodies
from .camera import CameraRig

RUN_SPEED = 4.2  # m/s (the run clip's pace)
WALK_SPEED = 1.5  # with the walk key held
ACCELERATION = 14.0  # m/s^2 towards the wanted speed
PUNCH_SECONDS = 0.6  # a punch's length (its clip at 1.4x), from the press
PUNCH_REACH = (0.15, 0.4)  # the part of it, in seconds, in which it knocks enemies down
HERO = 0  # the hero's row in Bodies


@dataclass
class Hero:
    """Resource: the hero's graph player, its punch and how long it cannot be hurt."""

    player: GraphPlayer
    velocity: np.ndarray  # the horizontal velocity it has built up (m/s)
    punching: float = -1.0  # seconds since the punch began (< 0: none)
    safe: float = 0.0  # seconds it cannot be hurt (after a hit)

    def reset(self) -> None:
        self.velocity[:] = 0.0
        self.punching, self.safe = -1.0, 0.0

    @property
    def striking(self) -> bool:
        return PUNCH_REACH[0] <= self.punching <= PUNCH_REACH[1]


def wanted_direction(app: App) -> np.ndarray:
    """The horizontal direction the movement keys ask for, turned by the camera: a unit vector
    (zero when none or opposite keys are held); without keys, the left stick's, as long as its
    tilt (so a half tilt walks and a full one runs)."""
    actions = app.resource(Actions)
    ahead = actions.axis("back", "forward")
    side = actions.axis("left", "right")
    forward, right = app.resource(CameraRig).ground_axes()
    if ahead or side:
        direction = forward * ahead + right * side
        length = np.linalg.norm(direction)
        return direction / length if length > 0 else np.zeros(3)
    x, y = actions.vector("move")  # the stick's y is down
    direction = forward * -y + right * x
    return direction / max(float(np.linalg.norm(direction)), 1.0)


def steer_hero(app: App) -> None:
    """UPDATE (playing): accelerate towards the keys' direction, jump, punch."""
    actions, bodies, hero = app.resource(Actions), app.resource(Bodies), app.resource(Hero)
    dt = app.time.fixed_dt
    speed = WALK_SPEED if actions.held("walk") else RUN_SPEED
    if hero.punching >= 0:  # a punch roots the hero
        speed = 0.0
    goal = wanted_direction(app) * speed
    change = goal - hero.velocity
    length = np.linalg.norm(change)
    if length > ACCELERATION * dt:
        change *= ACCELERATION * dt / length
    hero.velocity += change
    bodies.wish[HERO] = hero.velocity
    if actions.step_pressed("jump"):
        bodies.jump[HERO] = True
    if actions.step_pressed("punch") and hero.punching < 0 and bodies.chars.grounded[HERO]:
        hero.punching = 0.0
        from .sounds import play

        play(app, "swing")


def hero_clock(app: App) -> None:
    """UPDATE: the punch's and the safe time's clocks (in every screen)."""
    hero = app.resource(Hero)
    dt = app.time.fixed_dt
    hero.safe = max(hero.safe - dt, 0.0)
    if hero.punching >= 0:
        hero.punching += dt
        if hero.punching > PUNCH_SECONDS:
            hero.punching = -1.0


def animate_hero(app: App) -> None:
    """UPDATE, after the move: the graph's parameters from what the body did."""
    bodies, hero = app.resource(Bodies), app.resource(Hero)
    player = hero.player
    player.set("speed", float(bodies.speed[HERO]))
    player.set("airborne", float(bodies.airborne[HERO] > 0.12))
    player.set("punch", float(0 <= hero.punching < 0.12))
