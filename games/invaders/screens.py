"""What is drawn around the play: the HUD (score, hi-score, wave, lives; always there), the
title screen and the game over screen (entities of their states), and the key presses that
move between the screens."""

from __future__ import annotations

from dataclasses import dataclass, field

from sinewy.core import App, DespawnOnExit
from sinewy.fonts import Text
from sinewy.input import Actions
from sinewy.render import Sprite

from . import art
from .world import (
    ALIEN_COLORS,
    GREEN,
    GROUND_Y,
    HEIGHT,
    POINTS,
    SAUCER_COLOR,
    WIDTH,
    Animation,
    Game,
    Screen,
    sprite,
)

MAX_ICONS = 5
GAME_OVER_WAIT = 60  # steps before a key starts a new game
GAME_OVER_TIMEOUT = 900  # steps before the title comes back
GREY = (0.6, 0.6, 0.7, 1.0)


@dataclass
class Hud:
    """Resource: the HUD's texts and icons, and what they show."""

    score: Text
    hi_score: Text
    wave: Text
    lives: Text
    icons: list[Sprite] = field(default_factory=list)
    shown: tuple = ()


def spawn_hud(app: App) -> None:
    """STARTUP: the HUD and the ground line, for every screen."""
    top = HEIGHT - 4
    for label, x, align in (("SCORE", 8, "left"), ("HI-SCORE", WIDTH / 2, "center"),
                            ("WAVE", WIDTH - 8, "right")):
        app.spawn(Text(label, position=(x, top), align=align, anchor="top", color=GREY))
    values = [Text("", position=(x, top - 10), align=align, anchor="top")
              for x, align in ((8, "left"), (WIDTH / 2, "center"), (WIDTH - 8, "right"))]
    lives = Text("", position=(8, 3), anchor="bottom", color=GREEN)
    icons = [sprite(app, "cannon", (30 + 16 * i, 8), GREEN) for i in range(MAX_ICONS)]
    for component in (*values, lives, *icons):
        app.spawn(component)
    ground = sprite(app, "solid", (WIDTH / 2, GROUND_Y), GREEN)
    ground.scale = (WIDTH, 1)
    app.spawn(ground)
    app.insert_resource(Hud(*values, lives, icons))


def update_hud(app: App) -> None:
    """RENDER: the HUD shows the game's numbers (texts change only when they do)."""
    game, hud = app.resource(Game), app.resource(Hud)
    shown = (game.score, game.hi_score, game.wave, game.lives)
    if shown == hud.shown:
        return
    hud.shown = shown
    hud.score.text = f"{game.score:05d}"
    hud.hi_score.text = f"{game.hi_score:05d}"
    hud.wave.text = str(game.wave + 1)
    hud.lives.text = str(game.lives)
    for index, icon in enumerate(hud.icons):
        icon.color = (*GREEN[:3], 1.0 if index < game.lives - 1 else 0.0)


def key_name(app: App, action: str) -> str:
    """The first key bound to ``action``, as the screens name it."""
    bound = app.resource(Actions).bindings(action)
    return bound[0].upper().replace("_", " ") if bound else "?"


def show_title(app: App) -> None:
    """OnEnter(TITLE): the name, what each alien is worth, the keys."""
    app.resource(Game).steps = 0
    tag = DespawnOnExit(Screen.TITLE)
    app.spawn(Text("SINEWY", position=(WIDTH / 2, 214), align="center", anchor="top",
                   scale=3, color=GREEN), tag)
    app.spawn(Text("INVADERS", position=(WIDTH / 2, 186), align="center", anchor="top",
                   scale=2), tag)
    rows = [("saucer", "saucer", "= ? MYSTERY", SAUCER_COLOR)]
    rows += [(f"{name}0", f"{name}1", f"= {points} POINTS", color)
             for name, points, color in zip(art.ALIEN_KINDS, POINTS, ALIEN_COLORS, strict=True)]
    for index, (frame, other, label, color) in enumerate(rows):
        y = 146 - 16 * index
        flap = Animation((art.FRAMES[frame], art.FRAMES[other]), 30)
        app.spawn(sprite(app, frame, (76, y), color), flap, tag)
        app.spawn(Text(label, position=(90, y), anchor="middle"), tag)
    move = f"{key_name(app, 'left')}/{key_name(app, 'right')} MOVE"
    app.spawn(Text(f"{move}  {key_name(app, 'fire')} FIRES", position=(WIDTH / 2, 58),
                   align="center", anchor="middle", color=GREY), tag)
    app.spawn(Text(f"PRESS {key_name(app, 'fire')} TO PLAY", position=(WIDTH / 2, 76),
                   align="center", anchor="middle"), Blink(), tag)


def show_game_over(app: App) -> None:
    """OnEnter(GAME_OVER): the final score."""
    game = app.resource(Game)
    game.steps = 0
    tag = DespawnOnExit(Screen.GAME_OVER)
    app.spawn(Text("GAME OVER", position=(WIDTH / 2, 160), align="center", anchor="middle",
                   scale=2, color=SAUCER_COLOR), tag)
    app.spawn(Text(f"SCORE {game.score}   WAVE {game.wave + 1}", position=(WIDTH / 2, 130),
                   align="center", anchor="middle"), tag)
    app.spawn(Text(f"PRESS {key_name(app, 'fire')} TO PLAY AGAIN", position=(WIDTH / 2, 100),
                   align="center", anchor="middle"), Blink(GAME_OVER_WAIT), tag)


@dataclass
class Blink:
    """A text that blinks (shown half the time), from ``after`` steps of its screen on."""

    after: int = 0


def blink(app: App) -> None:
    """UPDATE: texts with ``Blink`` blink."""
    steps = app.resource(Game).steps
    for _, (text, blinking) in app.query(Text, Blink):
        visible = steps >= blinking.after and steps // 30 % 2 == 0
        text.color = (1.0, 1.0, 1.0, 1.0 if visible else 0.0)


def title_keys(app: App) -> None:
    """UPDATE in TITLE: ``fire`` starts a game."""
    game = app.resource(Game)
    game.steps += 1
    if app.resource(Actions).step_pressed("fire"):
        app.set_state(Screen.PLAYING)


def game_over_keys(app: App) -> None:
    """UPDATE in GAME_OVER: ``fire`` (after a moment) plays again; idle, the title returns."""
    game = app.resource(Game)
    game.steps += 1
    if game.steps > GAME_OVER_WAIT and app.resource(Actions).step_pressed("fire"):
        app.set_state(Screen.PLAYING)
    elif game.steps >= GAME_OVER_TIMEOUT:
        app.set_state(Screen.TITLE)
