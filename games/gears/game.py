"""sinewy gears: a third-person 3D game of skinned, animated robots on the engine's plugins.

    sinewy run games/gears                       # in a window: WASD or arrows, space, F, mouse
    sinewy run games/gears --headless --frames 900 --record build/demo/gears.gif

The hero (RobotExpressive, converted from glTF at start-up) runs, jumps and punches through a
level of boxes built in code: floors at several heights, a ramp, steps, walls and two moving
platforms, drawn with PBR materials under a shadowing sun and used as one collision triangle
mesh. Gears to collect hover on every floor; tinted robots wander and chase the hero. The
screens are game states: TITLE, PLAYING, PAUSED and GAME_OVER. Headless, without an input
script or replay, a computer player plays. At the end it prints the score and the FPS.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from sinewy.anim import spawn_asset
from sinewy.anim.events import AnimEvent
from sinewy.anim.graphfile import load_graph
from sinewy.anim.player import GraphPlayer
from sinewy.core import App, OnEnter, OnExit, Order, Stage, in_state
from sinewy.core.errors import SinewyError
from sinewy.input import Actions, load_action_map
from sinewy.render import RenderSettings, Sky, SunLight, spawn_light
from sinewy.render.submesh import Submesh

from . import hud
from .assets import SCALE, robot_snw
from .autopilot import Autopilot
from .bodies import Bodies, make_bodies, move_bodies
from .camera import SKY, follow, orbit, spawn_rig
from .enemies import TINTS, Enemies, animate_enemies, posts, steer_enemies
from .hero import HERO, Hero, animate_hero, hero_clock, steer_hero
from .level import build_level
from .pickups import collect, spawn_gears, spin
from .sounds import load_sounds, play
from .world import START, Game, Screen

KEYS = "keys.toml"
ENEMIES = 6  # the default count; GEARS_ENEMIES=N (0..12) changes it (the bench's knob)


def enemy_count(environ: dict[str, str] | None = None) -> int:
    environ = os.environ if environ is None else environ
    text = environ.get("GEARS_ENEMIES", str(ENEMIES))
    if not text.isdigit():
        raise SinewyError(f"GEARS_ENEMIES={text!r}: expected a whole number 0..12")
    return int(text)


def user_keys(environ: dict[str, str] | None = None) -> Path:
    """The user's own key bindings: ``$XDG_CONFIG_HOME/sinewy-gears/keys.toml``."""
    environ = os.environ if environ is None else environ
    config = environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(config) / "sinewy-gears" / KEYS


def tint(instance, color: tuple[float, float, float]) -> None:
    """Multiply the base colour of every submesh of a spawned robot by ``color``."""
    app, made = instance.app, {}
    for entity in instance.entities:
        submesh = app.get(entity, Submesh, None)
        if submesh is None:
            continue
        material = submesh.material
        if id(material) not in made:
            r, g, b, a = material.base_color
            made[id(material)] = replace(material, base_color=(r * color[0], g * color[1],
                                                                b * color[2], a))
        submesh.material = made[id(material)]


def start(app: App) -> None:
    """STARTUP: keys, light and sky, the level, the robots and their graphs, the camera, the
    gears, the HUD, the sounds; the computer player when headless with no input given."""
    actions = app.resource(Actions)
    actions.update(load_action_map(app.resolve_path(KEYS, what="key bindings")))
    if user_keys().is_file():
        actions.load(user_keys())
    app.insert_resource(Game())
    app.insert_resource(Sky(sky=(0.42, 0.52, 0.68), ground=(0.16, 0.14, 0.11), intensity=1.0))
    spawn_light(app, SunLight(illuminance=3.2, color=(1.0, 0.95, 0.85)), position=(0, 20, 0),
                target=(-7, 0, -5))
    app.insert_resource(build_level(app))
    robot = robot_snw(app)
    count = enemy_count()
    homes = posts(count)
    hero = spawn_asset(app, robot, position=START, scale=SCALE, clip="Idle")
    enemies = [spawn_asset(app, robot, position=home, scale=SCALE, clip="Idle")
               for home in homes]
    for k, enemy in enumerate(enemies):
        tint(enemy, TINTS[k % len(TINTS)])
    bodies = make_bodies([hero, *enemies], np.array([START, *homes], float).reshape(-1, 3))
    app.insert_resource(bodies)
    folder = Path(__file__).parent
    app.insert_resource(Hero(GraphPlayer.in_app(app, load_graph(folder / "hero.graph.toml"),
                                                [hero]), np.zeros(3)))
    enemy_player = GraphPlayer.in_app(app, load_graph(folder / "enemy.graph.toml"),
                                      enemies) if enemies else None
    app.insert_resource(Enemies(enemy_player, homes))
    spawn_rig(app)
    spawn_gears(app)
    hud.spawn_hud(app)
    load_sounds(app)
    if app.headless:
        app.plugin("input").use_source(Autopilot(app), fallback=True)
    app.insert_resource(Started(time.perf_counter()))


class Started:
    """Resource: the run's wall-clock start (for the report's FPS)."""

    def __init__(self, at: float) -> None:
        self.at = at


def new_game(app: App) -> None:
    """OnExit(TITLE), OnExit(GAME_OVER): everyone back at the start, every gear there."""
    from .pickups import Gears

    app.resource(Game).new_game()
    app.resource(Hero).reset()
    bodies, enemies = app.resource(Bodies), app.resource(Enemies)
    for row, feet in enumerate(bodies.starts):
        bodies.place(row, feet, yaw=np.pi if row == HERO else 0.0)
    enemies.reset()
    app.resource(Gears).reset()


def set_paused(paused: bool):
    """OnEnter / OnExit(PAUSED): the animation clocks stop and go on."""
    def system(app: App) -> None:
        speed = 0.0 if paused else 1.0
        app.resource(Hero).player.speed[:] = speed
        player = app.resource(Enemies).player
        if player is not None:
            player.speed[:] = speed
    system.__name__ = f"{'pause' if paused else 'resume'}_animation"
    return system


def running(app: App) -> bool:
    """Run condition: the world moves on every screen but PAUSED."""
    return app.state(Screen) is not Screen.PAUSED


def idle_hero(app: App) -> None:
    """UPDATE outside play: the hero stands; the title's camera circles it."""
    bodies = app.resource(Bodies)
    bodies.wish[HERO] = 0.0
    app.resource(Hero).velocity[:] = 0.0
    if app.state(Screen) is Screen.TITLE:
        from .camera import CameraRig

        app.resource(CameraRig).yaw += 0.25 * app.time.fixed_dt


def enemies_chase(app: App) -> None:
    steer_enemies(app, chase=app.state(Screen) is Screen.PLAYING)


def place_camera(app: App) -> None:
    """UPDATE, last: the camera follows the hero."""
    follow(app, app.resource(Bodies).feet[HERO])


def tick(app: App) -> None:
    """UPDATE (playing): the clock runs down; out of time or health, the game is over."""
    game = app.resource(Game)
    game.time_left -= app.time.fixed_dt
    game.clock += app.time.fixed_dt
    if game.over:
        play(app, "over")
        app.set_state(Screen.GAME_OVER)


def footsteps(app: App) -> None:
    """RENDER: a step sound for each footstep event of the graphs (the hero's louder)."""
    hero = app.resource(Hero)
    for event in app.read(AnimEvent):
        if event.name.startswith("step"):
            play(app, "step", pan=0.0 if event.player is hero.player else 0.3)


def report(app: App) -> None:
    """SHUTDOWN: say how it went."""
    if not app.has_resource(Started):  # the start failed: its error says why
        return
    game = app.resource(Game)
    seconds = max(time.perf_counter() - app.resource(Started).at, 1e-9)
    frames = app.time.frame
    mode = "headless" if app.headless else "window"
    print(f"gears: score {game.score}, best {game.best}, health {game.health}, knockouts "
          f"{game.knockouts}, {frames} frames in {seconds:.2f} s: {frames / seconds:.1f} FPS "
          f"({mode})")
    sys.stdout.flush()


def setup(app: App) -> None:
    """Add the game's states and systems (the plugins come from the installed ones)."""
    app.insert_resource(RenderSettings(640, 480, title="sinewy gears", fog_density=0.008,
                                       fog_color=SKY, shadow_distance=24.0,
                                       shadow_cascades=1))
    app.init_state(Screen.TITLE)
    playing = in_state(Screen.PLAYING)
    app.add_system(start, Stage.STARTUP)
    app.add_system(hud.show_title, OnEnter(Screen.TITLE))
    app.add_system(new_game, OnExit(Screen.TITLE))
    app.add_system(hud.show_paused, OnEnter(Screen.PAUSED))
    app.add_system(set_paused(True), OnEnter(Screen.PAUSED))
    app.add_system(set_paused(False), OnExit(Screen.PAUSED))
    app.add_system(hud.show_game_over, OnEnter(Screen.GAME_OVER))
    app.add_system(new_game, OnExit(Screen.GAME_OVER))
    app.add_system(hud.title_keys, Stage.UPDATE, order=Order.EARLY,
                   run_if=in_state(Screen.TITLE))
    app.add_system(hud.game_over_keys, Stage.UPDATE, order=Order.EARLY,
                   run_if=in_state(Screen.GAME_OVER))
    app.add_system(hud.pause_keys, Stage.UPDATE, order=Order.EARLY,
                   run_if=lambda a: a.state(Screen) in (Screen.PLAYING, Screen.PAUSED))
    app.add_system(orbit, Stage.UPDATE, order=Order.EARLY)
    app.add_system(hero_clock, Stage.UPDATE, run_if=running)
    app.add_system(steer_hero, Stage.UPDATE, run_if=playing)
    app.add_system(idle_hero, Stage.UPDATE,
                   run_if=lambda a: a.state(Screen) in (Screen.TITLE, Screen.GAME_OVER))
    app.add_system(enemies_chase, Stage.UPDATE, run_if=running)
    app.add_system(move_bodies, Stage.UPDATE, run_if=running)
    app.add_system(collect, Stage.UPDATE, run_if=playing)
    app.add_system(tick, Stage.UPDATE, run_if=playing)
    app.add_system(spin, Stage.UPDATE, order=Order.LATE, run_if=running)
    app.add_system(animate_hero, Stage.UPDATE, order=Order.LATE, run_if=running)
    app.add_system(animate_enemies, Stage.UPDATE, order=Order.LATE, run_if=running)
    app.add_system(place_camera, Stage.UPDATE, order=Order.LATE)
    app.add_system(footsteps, Stage.RENDER)
    app.add_system(hud.update_hud, Stage.RENDER)
    app.add_system(report, Stage.SHUTDOWN)
