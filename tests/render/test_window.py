"""A glfw window under a private Xvfb renders what headless renders; resize and close work."""

from __future__ import annotations

import glfw
import pytest
import render_scenes as scenes
from sinewy.core.app import App, Stage, Window
from sinewy.render.capture import Recorder
from sinewy.render.context import RenderContext, RenderContextError
from sinewy.render.plugin import RenderPlugin
from sinewy.render.system import Renderer

pytestmark = pytest.mark.gl


def test_window_renders_the_headless_frame(display: str, gl) -> None:
    windowed = scenes.render_scene(scenes.scene_3d_hud, headless=False)
    headless = scenes.render_scene(scenes.scene_3d_hud, headless=True)
    scenes.assert_similar(windowed, headless, f"window on {display} vs headless")


def test_window_resource_resize_and_close(display: str) -> None:
    app = App(plugins=[RenderPlugin(200, 100)])  # a display is there: a window opens
    scenes.scene_sprites(app)
    recorder = Recorder()
    app.insert_resource(recorder)
    seen: list[tuple[object, int, int]] = []

    def drive(app: App) -> None:
        window = app.resource(Window)
        seen.append((window.handle, window.width, window.height))
        if app.time.frame == 2:
            app.resource(Renderer).context.resize(300, 150)
        if app.time.frame == 5:
            glfw.set_window_should_close(window.handle, True)

    app.add_system(drive, Stage.INPUT)
    app.run(frames=50)  # closing the window ends the run after 6
    assert seen[0][0] is not None and seen[0][1:] == (200, 100)
    assert seen[-1][1:] == (300, 150)
    assert len(recorder.frames) == 6
    assert recorder.frames[0].shape == (100, 200, 3) and recorder.frames[-1].shape == (150, 300, 3)
    assert app.resource(Window).handle is None  # released at shutdown


def test_no_display_means_headless(monkeypatch: pytest.MonkeyPatch, gl) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    app = App(plugins=[RenderPlugin(64, 48)])  # not asked for headless, but no display
    handles = []
    app.add_system(lambda app: handles.append(app.resource(Window).handle), Stage.RENDER)
    app.run(frames=1)
    assert handles == [None]


def test_a_display_that_is_not_there_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DISPLAY", ":987")
    with pytest.warns(glfw.GLFWError), pytest.raises(
        RenderContextError, match=r"cannot initialise glfw: .*:987"
    ):
        RenderContext.create(64, 64)  # a display is named: a window is asked for

