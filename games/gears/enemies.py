"""The enemies: tinted robots on their own animation graph (``enemy.graph.toml``), wandering
near their post and chasing the hero when it comes near, punching it when they reach it; the
hero's punch knocks them down for a while. Steering is a few numpy lines for all of them: a
wander heading that drifts (a seeded random walk, so runs repeat), seeking the hero, turning
back home past a leash, turning away from what blocks them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sinewy.anim.player import GraphPlayer
from sinewy.core import App
from sinewy.core.errors import SinewyError

from .bodies import Bodies
from .hero import HERO, Hero
from .sounds import play
from .world import KNOCKOUT_POINTS, Game

WANDER_SPEED = 1.3  # m/s
CHASE_SPEED = 3.1  # slower than the hero's run: it can get away
SIGHT = 11.0  # m: closer than this (and about level) they chase
LEASH = 9.0  # m from their post: they turn back
REACH = 1.15  # m between centres: close enough to punch
PUNCH_HIT = 0.3  # s into their punch: the hero is hit (if still in reach)
COOLDOWN = 1.6  # s between an enemy's punches
DOWN_SECONDS = 3.0
KNOCKBACK = 5.0  # m/s of the push a hit gives
SAFE_SECONDS = 1.5  # the hero cannot be hurt again this long after a hit
# posts (x, floor y, z): on the plateau, the terrace and the pad, and about the ground
POSTS = [(11, 2.0, -8), (-8, 2.2, -12), (12, 0, 2), (-9, 2.2, 11), (-13, 0, -2), (2, 0, -11),
         (8, 0, 15), (-3, 0, 14), (15, 0, -15), (-15, 0, 15), (5, 0, 5), (-6, 0, 6)]
TINTS = [(1.0, 0.35, 0.3), (0.55, 0.35, 1.0), (0.3, 0.9, 0.45)]


@dataclass
class Enemies:
    """Resource: the enemies' graph player and their steering state (one row each; the
    body of enemy k is row k + 1 of Bodies)."""

    player: GraphPlayer | None
    posts: np.ndarray  # (E, 3) where each guards
    seed: int = 7
    heading: np.ndarray = field(init=False)
    cooldown: np.ndarray = field(init=False)  # s until it may punch again
    striking: np.ndarray = field(init=False)  # s into its punch (< 0: none)
    down: np.ndarray = field(init=False)  # s it stays down (> 0: knocked down)
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.reset()

    def __len__(self) -> int:
        return len(self.posts)

    def reset(self) -> None:
        n = len(self.posts)
        self.rng = np.random.default_rng(self.seed)
        self.heading = self.rng.uniform(-math.pi, math.pi, n)
        self.cooldown, self.down = np.zeros(n), np.zeros(n)
        self.striking = np.full(n, -1.0)


def posts(count: int) -> np.ndarray:
    """The first ``count`` posts (feet positions just above their floor)."""
    if not 0 <= count <= len(POSTS):
        raise SinewyError(f"GEARS_ENEMIES={count}: expected 0..{len(POSTS)}")
    return np.array([(x, y + 0.05, z) for x, y, z in POSTS[:count]], float).reshape(-1, 3)


def steer_enemies(app: App, chase: bool) -> None:
    """Wander, chase the hero (when ``chase``), punch it, stay down when knocked down."""
    enemies, bodies = app.resource(Enemies), app.resource(Bodies)
    n = len(enemies)
    if not n:
        return
    dt = app.time.fixed_dt
    rows = slice(1, n + 1)
    feet = bodies.feet[rows]
    to_hero = bodies.feet[HERO] - feet
    distance = np.hypot(to_hero[:, 0], to_hero[:, 2])
    sees = chase & (distance < SIGHT) & (np.abs(to_hero[:, 1]) < 1.2)
    enemies.heading += enemies.rng.normal(0.0, 0.35, n) * math.sqrt(dt * 4)
    home = enemies.posts - feet
    far = np.hypot(home[:, 0], home[:, 2]) > LEASH
    enemies.heading = np.where(far, np.arctan2(home[:, 0], home[:, 2]), enemies.heading)
    blocked = (bodies.speed[rows] < 0.3 * WANDER_SPEED) & ~sees & (enemies.down <= 0)
    enemies.heading[blocked] += math.pi / 2 * dt * 8  # turn away from what stops it
    wander = np.stack([np.sin(enemies.heading), np.zeros(n), np.cos(enemies.heading)], 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        seek = to_hero / np.maximum(distance, 1e-6)[:, None]
    seek[:, 1] = 0.0
    wish = np.where(sees[:, None], seek * CHASE_SPEED, wander * WANDER_SPEED)
    near = sees & (distance < REACH)
    wish[near] = seek[near] * 0.05  # face the hero, stay put
    busy = (enemies.down > 0) | (enemies.striking >= 0)
    wish[busy] = 0.0
    bodies.wish[rows] = wish
    _fight(app, enemies, bodies, near, distance, dt)


def _fight(app: App, enemies: Enemies, bodies: Bodies, near: np.ndarray,
           distance: np.ndarray, dt: float) -> None:
    """Punches both ways: the enemies' at the hero, the hero's at the enemies."""
    hero, game = app.resource(Hero), app.resource(Game)
    enemies.cooldown = np.maximum(enemies.cooldown - dt, 0)
    was_down = enemies.down > 0
    enemies.down = np.maximum(enemies.down - dt, 0)
    start = near & (enemies.cooldown <= 0) & (enemies.striking < 0) & (enemies.down <= 0)
    enemies.striking[start] = 0.0
    enemies.cooldown[start] = COOLDOWN
    active = enemies.striking >= 0
    before = enemies.striking.copy()
    enemies.striking[active] += dt
    lands = active & (before < PUNCH_HIT) & (enemies.striking >= PUNCH_HIT) & (
        distance < REACH + 0.3)
    if lands.any() and hero.safe <= 0:
        k = int(np.flatnonzero(lands)[0])
        away = bodies.feet[HERO] - bodies.feet[k + 1]
        away[1] = 0.0
        away /= max(float(np.linalg.norm(away)), 1e-6)
        bodies.push[HERO] += away * KNOCKBACK * dt * 4
        bodies.jump[HERO] = True  # knocked off its feet
        hero.safe = SAFE_SECONDS
        game.health -= 1
        game.hits_taken += 1
        play(app, "hit")
    enemies.striking[enemies.striking > 0.8] = -1.0
    if hero.striking:  # the hero's punch: enemies just in front of it go down
        ahead = bodies.forward(HERO)
        rel = bodies.feet[1:len(enemies) + 1] - bodies.feet[HERO]
        along = rel @ ahead
        across = np.hypot(*(rel - np.outer(along, ahead))[:, [0, 2]].T)
        struck = (along > 0) & (along < 1.5) & (across < 0.8) & (enemies.down <= 0) & (
            np.abs(rel[:, 1]) < 1.0)
        for k in np.flatnonzero(struck):
            enemies.down[k] = DOWN_SECONDS
            enemies.striking[k] = -1.0
            bodies.push[k + 1] += ahead * 0.4
            game.add(KNOCKOUT_POINTS)
            game.knockouts += 1
            play(app, "bonk")
    if enemies.player is not None:
        up = was_down & (enemies.down <= 0)
        enemies.cooldown[up] = COOLDOWN


def animate_enemies(app: App) -> None:
    """UPDATE, after the move: the graph's parameters from what each enemy does."""
    enemies, bodies = app.resource(Enemies), app.resource(Bodies)
    if enemies.player is None:
        return
    rows = slice(1, len(enemies) + 1)
    player = enemies.player
    player.parameters["speed"][:] = bodies.speed[rows]
    player.parameters["attack"][:] = (enemies.striking >= 0) & (enemies.striking < 0.15)
    player.parameters["down"][:] = enemies.down > 0
