"""sinewy invaders: a Space Invaders written as ECS systems on the engine's plugins.

    sinewy run games/invaders                       # in a window: arrows or A/D, space
    sinewy run games/invaders --headless --frames 1800 --record build/demo/invaders.gif

Render draws it (instanced sprites from one sheet of the game's own pixel art, a 2D camera
over the 224 x 256 playfield), input reads the keys through an action map (``keys.toml``),
collision finds what meets, fonts draws the HUD and screens, audio plays sounds synthesised at
start. The screens are game states: TITLE, PLAYING (entered again for each wave) and
GAME_OVER. Headless, without an input script or replay, a computer player plays.
At the end it prints the score, the frames and the frames per second.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from sinewy.core import App, OnEnter, OnExit, Order, Stage, in_state
from sinewy.input import Actions, load_action_map
from sinewy.render import Camera2D, RenderSettings, Sprites, Transforms, spawn_camera

from . import hits, play, screens
from .autopilot import Autopilot
from .hiscore import hiscore_path, load_hiscore, log, save_hiscore
from .sounds import load_sounds, stop
from .world import (
    HEIGHT,
    WIDTH,
    Art,
    Game,
    Saucer,
    Screen,
    spawn_cannon,
    spawn_fleet,
    spawn_shields,
)

SCALE = 2  # window pixels per playfield pixel
KEYS = "keys.toml"


def user_keys(environ: dict[str, str] | None = None) -> Path:
    """The user's own key bindings: ``$XDG_CONFIG_HOME/sinewy-invaders/keys.toml``."""
    environ = os.environ if environ is None else environ
    config = environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(config) / "sinewy-invaders" / KEYS


class Session:
    """Resource: the hi-score file, the score it holds, and the run's wall-clock start."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.saved = load_hiscore(path)
        self.started = 0.0

    def save(self, game: Game) -> None:
        """Write the hi-score when the game beat the one in the file."""
        if game.hi_score <= self.saved:
            return
        try:
            save_hiscore(self.path, game.hi_score)
        except OSError as exc:
            log.warning("invaders: cannot write the hi-score file %s: %s", self.path, exc)
            return
        self.saved = game.hi_score


def start(app: App) -> None:
    """STARTUP: keys, the hi-score, sounds, the camera and the HUD; the computer player when
    headless with no input given."""
    actions = app.resource(Actions)
    actions.update(load_action_map(app.resolve_path(KEYS, what="key bindings")))  # declares
    if user_keys().is_file():  # rebinds what it names
        actions.load(user_keys())
    session = Session(hiscore_path())
    app.insert_resource(session)
    app.insert_resource(Game(hi_score=session.saved))
    app.insert_resource(Art())
    sprites = app.resource(Sprites)
    sprites.interpolate = False  # pixel art stays on whole pixels: each frame draws its step,
    sprites.snap = True  # at the whole pixel nearest each thing's Transform
    app.resource(Transforms).interpolate = False
    load_sounds(app)
    spawn_camera(app, Camera2D(height=HEIGHT), position=(WIDTH / 2, HEIGHT / 2, 0))
    screens.spawn_hud(app)
    if app.headless:
        app.plugin("input").use_source(Autopilot(app), fallback=True)
    session.started = time.perf_counter()


def new_game(app: App) -> None:
    """OnExit(TITLE), OnExit(GAME_OVER): score and lives from the start."""
    app.resource(Game).new_game()


def new_wave(app: App) -> None:
    """OnEnter(PLAYING): the fleet of this wave, fresh shields, the cannon."""
    game = app.resource(Game)
    game.new_wave()
    spawn_fleet(app, game.wave)
    spawn_shields(app)
    spawn_cannon(app)


def end_wave(app: App) -> None:
    """OnExit(PLAYING): keep the hi-score; the saucer's sound ends with it."""
    app.resource(Session).save(app.resource(Game))
    for _, saucer in app.query(Saucer):
        stop(app, saucer.voice)


def report(app: App) -> None:
    """SHUTDOWN: keep the hi-score; say how it went."""
    if not app.has_resource(Session):  # the start failed: its error says why
        return
    session, game = app.resource(Session), app.resource(Game)
    session.save(game)
    seconds = max(time.perf_counter() - session.started, 1e-9)
    frames = app.time.frame
    mode = "headless" if app.headless else "window"
    print(f"invaders: score {game.score}, hi-score {game.hi_score}, wave {game.wave + 1}, "
          f"lives {game.lives}, {frames} frames in {seconds:.2f} s: {frames / seconds:.1f} "
          f"FPS ({mode})")
    sys.stdout.flush()


def setup(app: App) -> None:
    """Add the game's states and systems (the plugins come from the installed ones)."""
    app.insert_resource(RenderSettings(WIDTH * SCALE, HEIGHT * SCALE, title="sinewy invaders"))
    app.init_state(Screen.TITLE)
    playing = in_state(Screen.PLAYING)
    app.add_system(start, Stage.STARTUP)
    app.add_system(screens.show_title, OnEnter(Screen.TITLE))
    app.add_system(new_game, OnExit(Screen.TITLE))
    app.add_system(new_wave, OnEnter(Screen.PLAYING))
    app.add_system(end_wave, OnExit(Screen.PLAYING))
    app.add_system(screens.show_game_over, OnEnter(Screen.GAME_OVER))
    app.add_system(new_game, OnExit(Screen.GAME_OVER))
    app.add_system(screens.title_keys, Stage.UPDATE, run_if=in_state(Screen.TITLE))
    app.add_system(screens.game_over_keys, Stage.UPDATE, run_if=in_state(Screen.GAME_OVER))
    app.add_system(play.steer_cannon, Stage.UPDATE, order=Order.EARLY, run_if=playing)
    for system in (play.move_bodies, play.march, play.drop_bombs, play.fly_saucer,
                   play.expire, play.progress):
        app.add_system(system, Stage.UPDATE, run_if=playing)
    app.add_system(screens.blink, Stage.UPDATE, order=Order.LATE)
    app.add_system(play.animate, Stage.UPDATE, order=Order.LATE)
    app.add_system(play.flap, Stage.UPDATE, order=Order.LATE, run_if=playing)
    app.add_system(hits.resolve_hits, Stage.COLLISION, order=Order.LATE, run_if=playing)
    app.add_system(screens.update_hud, Stage.RENDER)
    app.add_system(report, Stage.SHUTDOWN)
