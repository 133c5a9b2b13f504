"""sinewy gears with a gamepad, played by a scripted pad (no pad is attached here): the start
button leaves the title, a half-tilted left stick walks the hero at half its running speed in
the camera's forward direction, a full tilt runs, and the right stick orbits the camera."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gl


def test_the_pad_starts_walks_runs_and_orbits(headless, tmp_path, monkeypatch) -> None:
    from gears import game
    from gears.camera import CameraRig
    from gears.hero import RUN_SPEED, Hero
    from gears.world import Screen
    from sinewy.core.app import App
    from sinewy.core.plugin import DefaultPlugins
    from sinewy.input import InputPlugin, PadAxes, PadConnect, Press, Release, ScriptedSource
    from sinewy.render import RenderSettings

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("GEARS_ENEMIES", "0")
    rest = (0.0, 0.0, 0.0, 0.0, -1.0, -1.0)  # glfw's axes: left x y, right x y, triggers
    # the raw tilt whose rescaled length (past the 0.15 dead zone) is a half: 0.15 + 0.5 * 0.85
    half = 0.15 + 0.5 * 0.85
    script = [(0, PadConnect(0, "Scripted Pad")), (0, PadAxes(0, rest)),
              (5, Press("pad0_start")), (6, Release("pad0_start")),
              (10, PadAxes(0, (0.0, -half, 0.0, 0.0, -1.0, -1.0))),  # left stick half up
              (70, PadAxes(0, (0.0, -1.0, 0.0, 0.0, -1.0, -1.0))),   # full up
              (130, PadAxes(0, (0.0, 0.0, 1.0, 0.0, -1.0, -1.0))),   # right stick right
              (160, PadAxes(0, rest))]
    app = App([DefaultPlugins(), InputPlugin(ScriptedSource(script))], headless=True,
              game_dir=Path(game.__file__).parent)
    with app.use_world():
        game.setup(app)
    app.insert_resource(RenderSettings(64, 48))
    app.startup()
    speeds, yaws, screens = [], [], []
    try:
        for _ in range(165):
            app.update()
            screens.append(app.state(Screen))
            speeds.append(np.linalg.norm(app.resource(Hero).velocity))
            yaws.append(app.resource(CameraRig).yaw)
        assert screens[4] is Screen.TITLE and screens[8] is Screen.PLAYING
        # the hero accelerates to the stick's share of its running speed and holds it
        assert speeds[65] == pytest.approx(0.5 * RUN_SPEED, rel=0.02)
        assert speeds[125] == pytest.approx(RUN_SPEED, rel=0.02)
        # the right stick pushed right turns the view as the mouse moved right does (yaw falls)
        turned = yaws[158] - yaws[131]
        assert turned < -0.5 and math.isclose(yaws[129], yaws[100], abs_tol=1e-9)
    finally:
        app.shutdown()
