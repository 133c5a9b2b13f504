"""Every character's body: the hero (row 0) and the enemies (rows 1..) share one
``CharacterControllers`` of capsules, moved against the level in one vectorised pass per step.

The hero's and the enemies' systems say where each wants to go (``wish``, horizontal m/s) and
ask for jumps; ``move_bodies`` adds gravity, the platform under each one and the push that keeps
characters apart, moves them, turns each towards where it moves and places its Transform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sinewy.collision.controller import CharacterControllers
from sinewy.core import App
from sinewy.core.math import quat_from_axis_angle

from .level import Level
from .sounds import play

GRAVITY = 20.0  # m/s^2
JUMP_SPEED = 7.2  # m/s up: about 1.3 m high
RADIUS, HEIGHT = 0.38, 1.75
TURN_RATE = 12.0  # rad/s towards the motion
FALL_LIMIT = -6.0  # below this a character is put back at its start
UP = np.float32([0, 1, 0])


@dataclass
class Bodies:
    """Resource: the capsules and what each character does this step."""

    chars: CharacterControllers
    instances: list  # the spawn_asset instances, one per row
    starts: np.ndarray  # where each starts (and comes back to when it falls out)
    wish: np.ndarray = field(init=False)  # (N, 3) horizontal velocity wanted, m/s
    vertical: np.ndarray = field(init=False)  # m/s up
    yaw: np.ndarray = field(init=False)  # radians about y; 0 faces +z
    speed: np.ndarray = field(init=False)  # horizontal m/s of the last step (animation)
    push: np.ndarray = field(init=False)  # (N, 3) separation and knock-backs for the next move
    jump: np.ndarray = field(init=False)  # jumps asked for this step
    airborne: np.ndarray = field(init=False)  # seconds since last grounded

    def __post_init__(self) -> None:
        n = len(self.chars)
        self.wish = np.zeros((n, 3))
        self.push = np.zeros((n, 3))
        self.vertical, self.speed = np.zeros(n), np.zeros(n)
        self.yaw, self.airborne = np.zeros(n), np.zeros(n)
        self.jump = np.zeros(n, bool)

    @property
    def feet(self) -> np.ndarray:
        return self.chars.positions

    def place(self, row: int, feet, yaw: float = 0.0) -> None:
        """Put character ``row`` at ``feet`` standing still, facing ``yaw``."""
        self.chars.positions[row] = feet
        self.vertical[row] = self.speed[row] = 0.0
        self.wish[row] = self.push[row] = 0.0
        self.yaw[row] = yaw
        self.chars.grounded[row] = False
        self.draw(row)

    def draw(self, row: int) -> None:
        """Place the character's Transform at its feet, turned to its yaw."""
        transform = self.instances[row].transform
        transform.position = self.chars.positions[row]
        transform.rotation = quat_from_axis_angle(UP, np.float32(self.yaw[row]))

    def forward(self, row: int | slice = slice(None)) -> np.ndarray:
        """The horizontal unit vector each character faces."""
        return np.stack([np.sin(self.yaw[row]), np.zeros_like(self.yaw[row]),
                         np.cos(self.yaw[row])], axis=-1)


def make_bodies(instances: list, starts: np.ndarray) -> Bodies:
    chars = CharacterControllers(starts, radius=RADIUS, height=HEIGHT, step_height=0.3,
                                 max_slope=40.0, snap=0.35)
    return Bodies(chars, instances, np.array(starts, float))


def move_bodies(app: App) -> None:
    """UPDATE: platforms first, then every character: gravity, jumps, carry, push, move."""
    bodies, level = app.resource(Bodies), app.resource(Level)
    dt = app.time.fixed_dt
    level.advance(dt)
    chars = bodies.chars
    grounded = chars.grounded.copy()
    carried = level.carry(chars.floor_triangle)
    bodies.vertical = np.where(grounded, 0.0, bodies.vertical - GRAVITY * dt)
    leap = bodies.jump & (grounded | (bodies.airborne < 0.1))  # a little after an edge too
    bodies.vertical[leap] = JUMP_SPEED
    if leap[0]:  # the hero's (row 0) leaves the ground
        play(app, "jump")
    bodies.jump[:] = False
    before = chars.positions.copy()
    step = bodies.wish * dt + bodies.push + carried
    step[:, 1] = bodies.vertical * dt
    bodies.push[:] = 0.0
    chars.move(level.mesh, step)
    moved = chars.positions - before - carried
    bodies.speed = np.hypot(moved[:, 0], moved[:, 2]) / dt
    hit_head = ~chars.grounded & (bodies.vertical > 0) & (moved[:, 1] < 0.5 * step[:, 1])
    bodies.vertical[hit_head] = 0.0
    bodies.airborne = np.where(chars.grounded, 0.0, bodies.airborne + dt)
    _turn(bodies, dt)
    _separate(bodies)
    fell = np.flatnonzero(chars.positions[:, 1] < FALL_LIMIT)
    for row in fell:
        bodies.place(int(row), bodies.starts[row])
    for row in range(len(chars)):
        bodies.draw(row)


def _turn(bodies: Bodies, dt: float) -> None:
    """Turn each character towards the way it wants to go, the short way round."""
    wish = bodies.wish
    moving = np.hypot(wish[:, 0], wish[:, 2]) > 0.1
    goal = np.arctan2(wish[:, 0], wish[:, 2])
    delta = (goal - bodies.yaw + math.pi) % (2 * math.pi) - math.pi
    turn = np.clip(delta, -TURN_RATE * dt, TURN_RATE * dt)
    bodies.yaw = np.where(moving, (bodies.yaw + turn + math.pi) % (2 * math.pi) - math.pi,
                          bodies.yaw)


def _separate(bodies: Bodies) -> None:
    """Characters closer than two radii (and at about one height) push each other apart,
    half each, in the next move (swept like any motion)."""
    p = bodies.chars.positions
    d = p[:, None, :] - p[None, :, :]
    flat = np.hypot(d[..., 0], d[..., 2])
    close = (flat < 2 * RADIUS) & (np.abs(d[..., 1]) < HEIGHT * 0.8)
    np.fill_diagonal(close, False)
    if not close.any():
        return
    overlap = np.where(close, 2 * RADIUS - flat, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = np.where(flat[..., None] > 1e-6, d / flat[..., None], (1.0, 0.0, 0.0))
    direction[..., 1] = 0.0
    bodies.push += 0.5 * (overlap[..., None] * direction).sum(axis=1)
