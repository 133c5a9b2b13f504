"""InputPlugin.use_source: a game installs its own input source, or a fallback one."""

from __future__ import annotations

import pytest
from sinewy.core import App, Stage
from sinewy.input.events import Press, Release
from sinewy.input.plugin import InputConfigError, InputPlugin
from sinewy.input.sources import ScriptedSource
from sinewy.input.state import InputState

SCRIPT = [(1, Press("space")), (3, Release("space")), (6, Press("a"))]


def held(app: App, frames: int) -> list[bool]:
    seen: list[bool] = []
    app.add_system(lambda app: seen.append(app.resource(InputState).held("space")), Stage.RENDER)
    app.run(frames=frames)
    return seen


def test_a_game_installs_its_source_in_setup() -> None:
    app = App([InputPlugin()], headless=True)
    assert app.plugin("input").use_source(ScriptedSource(SCRIPT))
    assert held(app, 6) == [False, True, True, False, False, False]


def test_a_fallback_source_gives_way_to_the_one_given() -> None:
    given = ScriptedSource([(0, Press("space"))])
    app = App([InputPlugin(given)], headless=True)
    assert not app.plugin("input").use_source(ScriptedSource(SCRIPT), fallback=True)
    assert held(app, 3) == [True, True, True]
    app = App([InputPlugin()], headless=True)
    assert app.plugin("input").use_source(ScriptedSource(SCRIPT), fallback=True)
    assert held(app, 3) == [False, True, True]


def test_use_source_after_the_first_frame_is_refused(tmp_path) -> None:
    app = App([InputPlugin()], headless=True)
    app.update()
    with pytest.raises(InputConfigError, match="after the first frame"):
        app.plugin("input").use_source(ScriptedSource(SCRIPT))
    script = tmp_path / "s.jsonl"
    script.write_text('{"format": "sinewy-input", "version": 1}\n')
    app = App([InputPlugin(script=script)], headless=True)
    with pytest.raises(InputConfigError, match="while script is given"):
        app.plugin("input").use_source(ScriptedSource(SCRIPT))
