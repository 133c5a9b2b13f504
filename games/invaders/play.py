"""The systems of a wave in play (``Stage.UPDATE``, once per fixed step, while PLAYING): the
cannon and its shot, the fleet's march, bombs, the saucer, effects, and the wave's progress."""

from __future__ import annotations

import numpy as np
from sinewy.core import App
from sinewy.input import Actions
from sinewy.render import Sprite, Transform

from . import art
from .sounds import pan, play, stop
from .world import (
    BOMB,
    BOMB_COLOR,
    BOMB_RELOAD,
    BOMB_SPEED,
    CANNON_RANGE,
    CANNON_SPEED,
    CANNON_Y,
    DYING_STEPS,
    EDGE,
    FLIGHT,
    GROUND_Y,
    MARCH_DX,
    MAX_BOMBS,
    SAUCER,
    SAUCER_COLOR,
    SAUCER_EVERY,
    SAUCER_MIN_ALIENS,
    SAUCER_POINTS,
    SAUCER_SPEED,
    SAUCER_Y,
    SHOT,
    SHOT_SPEED,
    START_PAUSE,
    STEP_DOWN,
    WAVE_PAUSE,
    WIDTH,
    Alien,
    Animation,
    Body,
    Bomb,
    Cannon,
    Fade,
    Game,
    Saucer,
    Screen,
    Shot,
    alien_positions,
    march_interval,
    position,
    spawn_body,
    spawn_cannon,
    spawn_effect,
)

ALIEN_HALF_WIDTH = 6  # half the ink width of every alien
SHOT_TOP = SAUCER_Y + 12


def first(app: App, component: type) -> int | None:
    """The entity with ``component`` (the one cannon, the one shot, the saucer), or None."""
    found = app.query(component)
    return found[0][0] if found else None


def steer_cannon(app: App) -> None:
    """The cannon moves by the left / right actions and fires on ``fire``: one shot at a time."""
    game = app.resource(Game)
    cannon = first(app, Cannon)
    if cannon is None or game.dying or game.invaded:
        return
    actions = app.resource(Actions)
    x = float(position(app, cannon)[0])
    speed = CANNON_SPEED * actions.axis("left", "right")
    app.get(cannon, Body).velocity[:] = (float(np.clip(x + speed, *CANNON_RANGE) - x), 0, 0)
    if actions.step_pressed("fire") and first(app, Shot) is None and not game.cleared:
        spawn_body(app, Shot(), "shot", (x, CANNON_Y + 6), (0, SHOT_SPEED), SHOT)
        game.shots_fired += 1
        play(app, "shoot", x)


def move_bodies(app: App) -> None:
    """Every body moves by its velocity (units per step)."""
    for _, (transform, body) in app.query(Transform, Body):
        transform.position = transform.position + body.velocity


def march(app: App) -> None:
    """The fleet moves as one block every ``march_interval(alive)`` steps: sideways, or one
    step down where it reached a side (then it turns). Each move is a beat of the march."""
    game = app.resource(Game)
    aliens = app.query(Alien, Transform)
    if not game.active or not aliens:
        return
    game.march_timer += 1
    if game.march_timer < march_interval(len(aliens)):
        return
    game.march_timer = 0
    move = (0, -STEP_DOWN, 0) if game.descend else (MARCH_DX * game.direction, 0, 0)
    game.descend = False
    for _, (_, transform) in aliens:
        transform.position = transform.position + np.array(move, np.float32)
    positions = alien_positions(app)
    xs = positions[:, 0]
    if game.direction > 0:
        turn = xs.max() + ALIEN_HALF_WIDTH + MARCH_DX > WIDTH - EDGE
    else:
        turn = xs.min() - ALIEN_HALF_WIDTH - MARCH_DX < EDGE
    if turn:
        game.descend, game.direction = True, -game.direction
    game.phase ^= 1
    play(app, f"beat{game.beat}")
    game.beat = (game.beat + 1) % 4
    if positions[:, 1].min() - 4 <= CANNON_Y + 4:  # the fleet reached the cannon's row
        kill_cannon(app, invaded=True)


def drop_bombs(app: App) -> None:
    """Every ``BOMB_RELOAD`` steps, while fewer than ``MAX_BOMBS`` fall, the lowest alien of a
    column drops a bomb: every other bomb from the column nearest the cannon."""
    game = app.resource(Game)
    positions = alien_positions(app)
    if not game.active or not len(positions):
        return
    game.bomb_timer -= 1
    if game.bomb_timer > 0:
        return
    game.bomb_timer = BOMB_RELOAD
    if len(app.query(Bomb)) >= MAX_BOMBS:
        return
    columns = np.unique(np.round(positions[:, 0]))
    aimed = game.rng.random() < 0.5
    cannon = first(app, Cannon)
    if aimed and cannon is not None:
        x = float(position(app, cannon)[0])
        column = columns[np.argmin(np.abs(columns - x))]
    else:
        column = columns[game.rng.integers(len(columns))]
    in_column = positions[np.round(positions[:, 0]) == column]
    lowest = in_column[np.argmin(in_column[:, 1])]
    kind = "zigzag" if aimed else "spike"
    spawn_body(app, Bomb(kind), f"{kind}0", (float(lowest[0]), float(lowest[1]) - 8),
               (0, -BOMB_SPEED), BOMB, BOMB_COLOR,
               (Animation((art.FRAMES[f"{kind}0"], art.FRAMES[f"{kind}1"]), 6),))


def fly_saucer(app: App) -> None:
    """Every ``SAUCER_EVERY`` steps (while enough aliens are left) the mystery saucer crosses
    the top, from the side that the count of shots fired picks; it leaves at the other."""
    game = app.resource(Game)
    saucer = first(app, Saucer)
    if saucer is not None:
        x = float(position(app, saucer)[0])
        voice = app.get(saucer, Saucer).voice
        if not FLIGHT[0] <= x <= FLIGHT[1]:
            stop(app, voice)
            app.despawn(saucer)
        elif voice is not None:
            voice.pan = pan(x)  # the warble follows it across
        return
    if not game.active:
        return
    game.saucer_timer -= 1
    if game.saucer_timer > 0:
        return
    game.saucer_timer = SAUCER_EVERY
    if len(app.query(Alien)) < SAUCER_MIN_ALIENS:
        return
    rightward = game.shots_fired % 2 == 0
    points = int(game.rng.choice(SAUCER_POINTS))
    entity = spawn_body(app, Saucer(points), "saucer",
                        (FLIGHT[0] if rightward else FLIGHT[1], SAUCER_Y),
                        (SAUCER_SPEED if rightward else -SAUCER_SPEED, 0), SAUCER, SAUCER_COLOR)
    app.get(entity, Saucer).voice = play(app, "saucer", FLIGHT[0] if rightward else FLIGHT[1])


def expire(app: App) -> None:
    """Effects end after their steps; the shot bursts at the top, bombs on the ground."""
    shots, bombs = app.query(Shot, Transform), app.query(Bomb, Transform)
    for entity, fade in app.query(Fade):
        fade.steps -= 1
        if fade.steps <= 0:
            app.despawn(entity)
    for entity, (_, transform) in shots:
        x, y, _ = transform.position
        if y > SHOT_TOP:
            app.despawn(entity)
            spawn_effect(app, "burst", (float(x), SHOT_TOP + 2), 12, SAUCER_COLOR)
    for entity, (_, transform) in bombs:
        x, y, _ = transform.position
        if y < GROUND_Y + 4:
            app.despawn(entity)
            spawn_effect(app, "splat", (float(x), GROUND_Y + 4), 12, BOMB_COLOR)


def kill_cannon(app: App, *, invaded: bool = False) -> None:
    """The cannon explodes (a life lost; all of them when the fleet landed); falling bombs are
    taken away."""
    game = app.resource(Game)
    cannon = first(app, Cannon)
    if game.dying or cannon is None:
        return
    x, y, _ = position(app, cannon)
    app.despawn(cannon)
    for bomb, _ in app.query(Bomb):
        app.despawn(bomb)
    wreck = (art.FRAMES["wreck0"], art.FRAMES["wreck1"])
    spawn_effect(app, "wreck0", (float(x), float(y)), DYING_STEPS, (0.35, 1.0, 0.45, 1.0),
                 Animation(wreck, 5))
    game.dying = DYING_STEPS
    game.invaded = game.invaded or invaded
    game.lives = 0 if game.invaded else game.lives - 1
    play(app, "explosion", float(x))


def progress(app: App) -> None:
    """The wave's clock: the pause before it marches, the cannon's explosion (then a new cannon
    or the game over), and the pause after the last alien (then the next wave, lower)."""
    game = app.resource(Game)
    game.steps += 1
    if game.pause:
        game.pause -= 1
    if game.dying:
        game.dying -= 1
        if not game.dying:
            if game.lives <= 0:
                app.set_state(Screen.GAME_OVER)
                return
            spawn_cannon(app)
            game.pause = START_PAUSE // 2
    if not app.query(Alien) and not game.cleared and not game.dying:
        game.cleared = WAVE_PAUSE
    elif game.cleared:
        game.cleared -= 1
        if not game.cleared:
            game.wave += 1
            app.set_state(Screen.PLAYING)  # leave and enter again: the next wave


def animate(app: App) -> None:
    """Sprites with an ``Animation`` show its frames in turn."""
    steps = app.resource(Game).steps
    for _, (sprite, animation) in app.query(Sprite, Animation):
        sprite.frame = animation.frames[steps // animation.period % len(animation.frames)]


def flap(app: App) -> None:
    """Each alien shows the pose of the march's beat (while PLAYING)."""
    phase = app.resource(Game).phase
    for _, (alien, sprite) in app.query(Alien, Sprite):
        sprite.frame = alien.frame + phase
