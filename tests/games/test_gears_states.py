"""sinewy gears' screens, played with scripted key presses: Return leaves the title, P pauses
(the hero, the enemies and the clock stand still) and goes on, no health left is the game
over, and Return after it starts a new game from the start."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gl


def test_title_play_pause_and_game_over(headless, tmp_path, monkeypatch) -> None:
    from gears import game
    from gears.bodies import Bodies
    from gears.world import HEALTH, ROUND_SECONDS, START, Game, Screen
    from sinewy.core.app import App
    from sinewy.core.plugin import DefaultPlugins
    from sinewy.input import InputPlugin, Press, Release, ScriptedSource
    from sinewy.render import RenderSettings

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    monkeypatch.setenv("GEARS_ENEMIES", "3")
    script = [(5, Press("enter")), (6, Release("enter")), (10, Press("w")),
              (40, Press("p")), (41, Release("p")), (70, Press("p")), (71, Release("p")),
              (90, Release("w")), (170, Press("enter")), (171, Release("enter"))]
    app = App([DefaultPlugins(), InputPlugin(ScriptedSource(script))], headless=True,
              game_dir=Path(game.__file__).parent)
    with app.use_world():
        game.setup(app)
    app.insert_resource(RenderSettings(64, 48))
    app.startup()
    seen = []
    try:
        for _ in range(100):
            app.update()
            bodies, state = app.resource(Bodies), app.resource(Game)
            seen.append((app.state(Screen), state.time_left, bodies.feet.copy()))
        screens = [s for s, _, _ in seen]
        assert screens[4] is Screen.TITLE and screens[8] is Screen.PLAYING
        assert set(screens[43:70]) == {Screen.PAUSED}
        assert screens[75] is Screen.PLAYING
        paused = seen[43:70]
        assert len({t for _, t, _ in paused}) == 1  # the clock stood still
        assert all(np.array_equal(paused[0][2], f) for _, _, f in paused)  # everyone did
        assert seen[-1][1] < paused[0][1] < ROUND_SECONDS  # it ran before and after
        walked = np.linalg.norm(seen[39][2][0] - START)
        assert walked > 1.0  # W walked the hero while playing
        app.resource(Game).health = 0  # knocked out
        for _ in range(3):
            app.update()
        assert app.state(Screen) is Screen.GAME_OVER
        for _ in range(70):  # Return at frame 170, past the game over's wait
            app.update()
        state = app.resource(Game)
        assert app.state(Screen) is Screen.PLAYING
        assert (state.health, state.score) == (HEALTH, 0) and state.time_left > ROUND_SECONDS - 1
        assert np.linalg.norm(app.resource(Bodies).feet[0] - START) < 0.1  # back at the start
    finally:
        app.shutdown()
