"""The live glfw source on a real window under Xvfb, driven by real X events (xdotool/XTEST)."""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import glfw
import pytest
from sinewy.input.sources import GlfwSource
from sinewy.input.state import InputState

pytestmark = pytest.mark.timeout(60)


def xdotool(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, env=dict(os.environ), timeout=10)


class Frames:
    """Drives InputState from a source one frame at a time, after letting X deliver."""

    def __init__(self, source: GlfwSource) -> None:
        self.source = source
        self.state = InputState()

    def next(self, settle: float = 0.3) -> InputState:
        glfw.wait_events_timeout(settle)
        time.sleep(0.02)
        self.state.begin_frame()
        for event in self.source.poll(self.state.frame):
            self.state.apply(event)
        return self.state


@pytest.fixture
def need_xdotool() -> None:
    if shutil.which("xdotool") is None:
        pytest.skip("xdotool is not installed (apt-get install xdotool) to send real X events")


def test_real_x_events_become_frame_state(glfw_window, need_xdotool):
    xid = str(glfw.get_x11_window(glfw_window))
    xdotool("windowfocus", "--sync", xid)
    source = GlfwSource(glfw_window)
    frames = Frames(source)
    frames.next(0.0)

    xdotool("mousemove", "--window", xid, "30", "40")
    state = frames.next()
    assert state.cursor == (30.0, 40.0)

    xdotool("keydown", "a")
    state = frames.next()
    assert state.pressed("a") and state.held("a") and not state.released("a")
    state = frames.next(0.05)
    assert not state.pressed("a") and state.held("a")
    xdotool("keyup", "a")
    state = frames.next()
    assert state.released("a") and not state.held("a")

    xdotool("keydown", "Left", "keydown", "space")
    state = frames.next()
    assert state.pressed("left") and state.pressed("space")
    xdotool("keyup", "Left", "keyup", "space")
    state = frames.next()
    assert state.released("left") and state.released("space") and not state.held_controls

    xdotool("mousemove", "--window", xid, "100", "50")
    xdotool("click", "1")
    state = frames.next()
    assert state.cursor == (100.0, 50.0)
    assert state.cursor_delta == (70.0, 10.0)
    assert state.pressed("mouse_left") and state.released("mouse_left")
    assert not state.held("mouse_left")

    xdotool("mousedown", "3")
    state = frames.next()
    assert state.pressed("mouse_right") and state.held("mouse_right")
    xdotool("mouseup", "3")
    state = frames.next()
    assert state.released("mouse_right")

    xdotool("click", "4", "click", "4")
    state = frames.next()
    assert state.scroll == (0.0, 2.0)

    xdotool("type", "hi")
    state = frames.next()
    assert state.text == "hi"
    assert state.pressed("h") and state.released("i")
    source.close()


def test_callbacks_of_others_are_chained_and_restored(glfw_window, need_xdotool):
    xid = str(glfw.get_x11_window(glfw_window))
    xdotool("windowfocus", "--sync", xid)
    seen: list[tuple[int, int]] = []
    glfw.set_key_callback(glfw_window, lambda _w, key, _sc, action, _m: seen.append((key, action)))
    source = GlfwSource(glfw_window)
    frames = Frames(source)
    xdotool("key", "Escape")
    state = frames.next()
    assert state.pressed("escape") and state.released("escape")
    assert seen == [(glfw.KEY_ESCAPE, glfw.PRESS), (glfw.KEY_ESCAPE, glfw.RELEASE)]

    source.close()
    xdotool("key", "x")
    glfw.wait_events_timeout(0.3)
    time.sleep(0.02)
    glfw.poll_events()
    assert seen[2:] == [(glfw.KEY_X, glfw.PRESS), (glfw.KEY_X, glfw.RELEASE)]
    assert source.poll(99) == []


def test_source_starts_with_the_current_cursor_and_rejects_a_missing_window(glfw_window):
    glfw.set_cursor_pos(glfw_window, 12.0, 34.0)
    source = GlfwSource(glfw_window, poll_events=False)
    state = InputState()
    state.begin_frame()
    for event in source.poll(0):
        state.apply(event)
    assert state.cursor == (12.0, 34.0)
    source.close()
    with pytest.raises(ValueError, match=r"Window\.handle is None"):
        GlfwSource(None)


def test_live_window_session_recorded_then_replayed_headless(glfw_window, need_xdotool, tmp_path):
    """The plugin reads the Window resource's glfw handle; the recording replays exactly."""
    from sinewy.core.app import App, Stage, Window
    from sinewy.input.actions import Actions
    from sinewy.input.plugin import InputPlugin

    xid = str(glfw.get_x11_window(glfw_window))
    xdotool("windowfocus", "--sync", xid)
    path = tmp_path / "live.jsonl"
    bindings = {"fire": ["space", "mouse_left"], "left": "a", "right": "d"}

    def make(plugin: InputPlugin, **options) -> tuple[App, list]:
        app = App([plugin], **options)
        trace: list = []

        def observe(app: App) -> None:
            actions = app.resource(Actions)
            state = app.resource(InputState)
            trace.append((actions.pressed("fire"), actions.held("fire"), actions.released("fire"),
                          actions.axis("left", "right"), app.time.step, state.snapshot()))

        app.add_system(observe, Stage.RENDER)
        return app, trace

    app, live = make(InputPlugin(actions=bindings, record=path))
    app.insert_resource(Window(handle=glfw_window, width=320, height=240))
    script = [("mousemove", "--window", xid, "50", "60"), ("keydown", "d"), (), ("keyup", "d"),
              ("click", "1"), ("keydown", "space"), ("keyup", "space"), ("keydown", "a"), ()]
    for command in script:
        if command:
            xdotool(*command)
        glfw.wait_events_timeout(0.3 if command else 0.02)
        time.sleep(0.02)
        app.update()
    app.shutdown()
    assert [row[:4] for row in live] == [
        (False, False, False, 0.0),  # mouse moved
        (False, False, False, 1.0),  # d down
        (False, False, False, 1.0),
        (False, False, False, 0.0),  # d up
        (True, False, True, 0.0),  # click: pressed and released in one frame
        (True, True, False, 0.0),  # space down
        (False, False, True, 0.0),  # space up
        (False, False, False, -1.0),  # a down
        (False, False, False, -1.0),
    ]
    assert live[0][5][4] == (50.0, 60.0)

    replay_app, replayed = make(InputPlugin(replay=path, actions=bindings), headless=True)
    replay_app.run()
    assert replayed == live


@pytest.mark.gl
def test_render_plugin_window_drives_actions(xvfb_display, need_xdotool, monkeypatch):
    """With the render plugin's real window (its Window resource), X key presses reach Actions."""
    from sinewy.core.app import App, Stage, Window
    from sinewy.input.actions import Actions
    from sinewy.input.plugin import InputPlugin
    from sinewy.render.plugin import RenderPlugin

    monkeypatch.setenv("DISPLAY", xvfb_display)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    app = App([RenderPlugin(160, 120, headless=False), InputPlugin(actions={"jump": "space"})])
    seen: list[tuple[bool, bool, bool]] = []

    def observe(app: App) -> None:
        actions = app.resource(Actions)
        seen.append((actions.pressed("jump"), actions.held("jump"), actions.released("jump")))

    app.add_system(observe, Stage.COLLISION)
    app.startup()
    try:
        xid = str(glfw.get_x11_window(app.resource(Window).handle))
        xdotool("windowfocus", "--sync", xid)
        for command in (None, ("keydown", "space"), None, ("keyup", "space"), None):
            if command:
                xdotool(*command)
            glfw.wait_events_timeout(0.3 if command else 0.02)
            time.sleep(0.02)
            app.update()
    finally:
        app.shutdown()
    assert seen == [
        (False, False, False),
        (True, True, False),
        (False, True, False),
        (False, False, True),
        (False, False, False),
    ]
