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
