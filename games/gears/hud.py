"""What is drawn over the 3D view with the fonts plugin, under a 2D camera: the HUD (score,
time, health; always there) and the title, paused and game over screens (entities of their
states), and the keys that move between the screens."""

from __future__ import annotations

from dataclasses import dataclass

from sinewy.core import App, DespawnOnExit
from sinewy.fonts import Text
from sinewy.input import Actions
from sinewy.render import Camera2D, RenderSettings

from .world import HEALTH, Game, Screen

GOLD = (1.0, 0.8, 0.3, 1.0)
WHITE = (1.0, 1.0, 1.0, 1.0)
RED = (1.0, 0.35, 0.3, 1.0)
GAME_OVER_WAIT = 60  # steps before a key starts a new game
GAME_OVER_TIMEOUT = 900  # steps before the title comes back


@dataclass
class Hud:
    """Resource: the HUD's texts and what they show."""

    score: Text
    time: Text
    health: Text
    size: tuple[int, int]
    shown: tuple = ()


def spawn_hud(app: App) -> None:
    """STARTUP: a 2D camera over the 3D one and the HUD's texts."""
    settings = app.resource(RenderSettings)
    w, h = settings.width, settings.height
    app.spawn(Camera2D(clear_color=None, order=1))
    big = hud_scale(h)
    score = Text("", position=(12, h - 10), anchor="top", scale=big, color=GOLD)
    time = Text("", position=(w / 2, h - 10), align="center", anchor="top", scale=big)
    health = Text("", position=(w - 12, h - 10), align="right", anchor="top", scale=big,
                  color=RED)
    for text in (score, time, health):
        app.spawn(text)
    app.insert_resource(Hud(score, time, health, (w, h)))


def hud_scale(height: int) -> int:
    """Font pixels per screen pixel: 2 at 480 lines, never under 1."""
    return max(1, round(height / 240))


def update_hud(app: App) -> None:
    """RENDER: the HUD shows the game's numbers (texts change only when they do)."""
    game, hud = app.resource(Game), app.resource(Hud)
    seconds = max(int(game.time_left + 0.999), 0)
    shown = (game.score, seconds, game.health)
    if shown == hud.shown:
        return
    hud.shown = shown
    hud.score.text = f"SCORE {game.score}"
    hud.time.text = f"{seconds // 60}:{seconds % 60:02d}"
    hud.health.text = "HEALTH " + "#" * max(game.health, 0) + "." * (HEALTH - max(game.health, 0))


def key_name(app: App, action: str) -> str:
    """The first key bound to ``action``, as the screens name it."""
    bound = app.resource(Actions).bindings(action)
    return bound[0].upper().replace("_", " ") if bound else "?"


def _lines(app: App, screen: Screen, lines: list[tuple[str, float, int, tuple]]) -> None:
    w, h = app.resource(Hud).size
    tag = DespawnOnExit(screen)
    for text, y, scale, color in lines:
        app.spawn(Text(text, position=(w / 2, h * y), align="center", anchor="middle",
                       scale=max(1, round(scale * hud_scale(h) / 2)), color=color), tag)


def show_title(app: App) -> None:
    """OnEnter(TITLE): the name, the goal, the keys."""
    app.resource(Game).steps = 0
    keys = (f"{key_name(app, 'forward')}{key_name(app, 'left')}{key_name(app, 'back')}"
            f"{key_name(app, 'right')} MOVE   {key_name(app, 'jump')} JUMPS   "
            f"{key_name(app, 'punch')} PUNCHES   MOUSE LOOKS")
    _lines(app, Screen.TITLE, [
        ("SINEWY GEARS", 0.70, 5, GOLD),
        ("COLLECT THE GEARS, PUNCH THE ROBOTS THAT COME FOR YOU", 0.56, 1, WHITE),
        (keys, 0.50, 1, WHITE),
        (f"PRESS {key_name(app, 'start')} TO PLAY", 0.38, 2, WHITE),
    ])


def show_paused(app: App) -> None:
    """OnEnter(PAUSED)."""
    _lines(app, Screen.PAUSED, [("PAUSED", 0.6, 4, WHITE),
                                (f"{key_name(app, 'pause')} GOES ON", 0.48, 2, WHITE)])


def show_game_over(app: App) -> None:
    """OnEnter(GAME_OVER): the final score."""
    game = app.resource(Game)
    game.steps = 0
    why = "OUT OF TIME" if game.health > 0 else "KNOCKED OUT"
    _lines(app, Screen.GAME_OVER, [
        ("GAME OVER", 0.66, 5, RED), (why, 0.55, 2, WHITE),
        (f"SCORE {game.score}   BEST {game.best}   ROBOTS DOWN {game.knockouts}", 0.47, 2,
         GOLD),
        (f"PRESS {key_name(app, 'start')} TO PLAY AGAIN", 0.36, 2, WHITE)])


def title_keys(app: App) -> None:
    """UPDATE in TITLE: ``start`` starts a game."""
    game = app.resource(Game)
    game.steps += 1
    if app.resource(Actions).step_pressed("start"):
        app.set_state(Screen.PLAYING)


def pause_keys(app: App) -> None:
    """UPDATE in PLAYING and PAUSED: ``pause`` toggles."""
    if app.resource(Actions).step_pressed("pause"):
        paused = app.state(Screen) is Screen.PAUSED
        app.set_state(Screen.PLAYING if paused else Screen.PAUSED)


def game_over_keys(app: App) -> None:
    """UPDATE in GAME_OVER: ``start`` (after a moment) plays again; idle, the title returns."""
    game = app.resource(Game)
    game.steps += 1
    if game.steps > GAME_OVER_WAIT and app.resource(Actions).step_pressed("start"):
        app.set_state(Screen.PLAYING)
    elif game.steps >= GAME_OVER_TIMEOUT:
        app.set_state(Screen.TITLE)
