"""Input sources: where a frame's events come from, behind one interface.

- :class:`GlfwSource`: the live window, through glfw callbacks on ``Window.handle``, and the
  gamepads, through glfw's gamepad API.
- :class:`ScriptedSource`: a list of timed events (headless runs, tests, replays of a file).
- :class:`RecordingSource`: wraps another source and writes what it delivered to a file.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import glfw
from sinewy.input.actions import Actions
from sinewy.input.events import (
    CursorMove,
    InputEvent,
    PadAxes,
    PadConnect,
    PadDisconnect,
    Press,
    Release,
    Scroll,
    Text,
    TimedEvent,
)
from sinewy.input.gamepad import AXES, BUTTONS, MAX_PADS, REST_AXES
from sinewy.input.keys import BUTTON_NAME_OF_CODE, KEY_NAME_OF_CODE
from sinewy.input.recording import InputLog, read_input_file, write_input_file

if TYPE_CHECKING:
    from sinewy.core.app import App


class InputSource(ABC):
    """Delivers the input events of each frame, in the order they happened."""

    @abstractmethod
    def poll(self, frame: int) -> list[InputEvent]:
        """The events of input frame ``frame`` (called once per frame, frames in order)."""

    def close(self) -> None:  # noqa: B027 - most sources hold nothing to release
        """Release what the source holds (callbacks, files); called once at shutdown."""


class ActionSource(InputSource):
    """A computer player: each frame ``decide()`` names the actions to hold, and the first
    control bound to each (in the App's ``Actions``) is pressed while it is named and released
    once it is not. An action with no control bound is not pressed."""

    def __init__(self, app: App) -> None:
        self.app = app
        self.held: set[str] = set()  # the controls pressed now

    @abstractmethod
    def decide(self) -> Iterable[str]:
        """The actions to hold this frame."""

    def poll(self, frame: int) -> list[InputEvent]:
        wanted = {key for action in self.decide() if (key := self.control(action)) is not None}
        events: list[InputEvent] = [Release(key) for key in sorted(self.held - wanted)]
        events += [Press(key) for key in sorted(wanted - self.held)]
        self.held = wanted
        return events

    def control(self, action: str) -> str | None:
        """The first control bound to ``action``; None when it is unbound."""
        bound = self.app.resource(Actions).bindings(action)
        return bound[0] if bound else None


class ScriptedSource(InputSource):
    """Timed events ``(frame, event)`` played back at their frames (late ones at the next poll)."""

    def __init__(self, events: Iterable[TimedEvent], *, frames: int | None = None) -> None:
        self.events: list[TimedEvent] = sorted(events, key=lambda timed: timed[0])
        self.frames = frames
        """How many frames the scripted session lasts (from a recording's header), if known."""
        self._next = 0

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> ScriptedSource:
        """Play the events of an input file (a script or a recording)."""
        log = read_input_file(path)
        return cls(log.events, frames=log.frames)

    @property
    def finished(self) -> bool:
        """True once every event has been delivered."""
        return self._next >= len(self.events)

    def poll(self, frame: int) -> list[InputEvent]:
        start = self._next
        end = start
        while end < len(self.events) and self.events[end][0] <= frame:
            end += 1
        self._next = end
        return [event for _, event in self.events[start:end]]


class RecordingSource(InputSource):
    """Passes on the events of ``inner`` and writes them to ``path`` when closed (atomically).

    ``frame_dt``, when given, returns the current frame's clock seconds (``lambda: app.time.dt``);
    the recording then keeps the frame times, so that a replay runs the same fixed steps.
    """

    def __init__(
        self,
        inner: InputSource,
        path: str | os.PathLike[str],
        *,
        fixed_dt: float | None = None,
        frame_dt: Callable[[], float] | None = None,
    ) -> None:
        self.inner = inner
        self.path = Path(path)
        self.fixed_dt = fixed_dt
        self.frame_dt = frame_dt
        self.events: list[TimedEvent] = []
        self.frame_dts: list[tuple[int, float]] = []
        self.frames = 0
        self._closed = False

    def poll(self, frame: int) -> list[InputEvent]:
        if self.frame_dt is not None:
            dt = self.frame_dt()
            if not self.frame_dts or self.frame_dts[-1][1] != dt:
                self.frame_dts.append((frame, dt))
        events = self.inner.poll(frame)
        self.events.extend((frame, event) for event in events)
        self.frames = frame + 1
        return events

    def save(self) -> None:
        """Write what was recorded so far."""
        log = InputLog(list(self.events), self.frames, self.fixed_dt, list(self.frame_dts))
        write_input_file(self.path, log)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.save()
        finally:
            self.inner.close()


_CALLBACK_SETTERS = {
    "key": glfw.set_key_callback,
    "mouse_button": glfw.set_mouse_button_callback,
    "cursor_pos": glfw.set_cursor_pos_callback,
    "scroll": glfw.set_scroll_callback,
    "char": glfw.set_char_callback,
}


class GlfwSource(InputSource):
    """The live glfw window ``handle``: its key, button, cursor, scroll and char callbacks, and
    the gamepads (unless ``gamepads=False``).

    Callbacks another plugin set before keep being called (they are chained and restored on
    :meth:`close`). ``poll`` calls ``glfw.poll_events()`` first unless ``poll_events=False``
    (when something else polls once per frame before the INPUT stage). Key repeats are ignored;
    consecutive cursor moves and consecutive characters are merged within a frame. Gamepads are
    read once a poll, after the events (see :class:`Gamepads`).
    """

    def __init__(self, handle: Any, *, poll_events: bool = True, gamepads: bool = True) -> None:
        if handle is None:
            raise ValueError("GlfwSource needs a glfw window handle (Window.handle is None)")
        self.handle = handle
        self.poll_events = poll_events
        self._queue: list[InputEvent] = []
        self._previous: dict[str, Callable[..., Any] | None] = {}
        ours = {
            "key": self._on_key,
            "mouse_button": self._on_mouse_button,
            "cursor_pos": self._on_cursor_pos,
            "scroll": self._on_scroll,
            "char": self._on_char,
        }
        for kind, setter in _CALLBACK_SETTERS.items():
            self._previous[kind] = setter(handle, ours[kind])
        x, y = glfw.get_cursor_pos(handle)
        self._queue.append(CursorMove(float(x), float(y)))
        self.gamepads = Gamepads() if gamepads else None

    def poll(self, frame: int) -> list[InputEvent]:
        if self.poll_events:
            glfw.poll_events()
        events, self._queue = self._queue, []
        if self.gamepads is not None:
            events += self.gamepads.poll()
        return events

    def close(self) -> None:
        # pyGLFW wraps even a None callback in a Python trampoline that then calls 0, so an
        # unset slot is restored with a callback that does nothing.
        for kind, setter in _CALLBACK_SETTERS.items():
            setter(self.handle, self._previous.get(kind) or _ignore)
        self._previous.clear()
        if self.gamepads is not None:
            self.gamepads.close()

    def _chain(self, kind: str, *args: Any) -> None:
        previous = self._previous.get(kind)
        if previous is not None:
            previous(*args)

    def _on_key(self, window: Any, key: int, scancode: int, action: int, mods: int) -> None:
        name = KEY_NAME_OF_CODE.get(key)
        if name is not None:
            self._push_edge(name, action)
        self._chain("key", window, key, scancode, action, mods)

    def _on_mouse_button(self, window: Any, button: int, action: int, mods: int) -> None:
        name = BUTTON_NAME_OF_CODE.get(button)
        if name is not None:
            self._push_edge(name, action)
        self._chain("mouse_button", window, button, action, mods)

    def _on_cursor_pos(self, window: Any, x: float, y: float) -> None:
        if self._queue and isinstance(self._queue[-1], CursorMove):
            self._queue.pop()
        self._queue.append(CursorMove(float(x), float(y)))
        self._chain("cursor_pos", window, x, y)

    def _on_scroll(self, window: Any, dx: float, dy: float) -> None:
        self._queue.append(Scroll(float(dx), float(dy)))
        self._chain("scroll", window, dx, dy)

    def _on_char(self, window: Any, codepoint: int) -> None:
        char = chr(codepoint)
        if self._queue and isinstance(self._queue[-1], Text):
            char = self._queue.pop().text + char
        self._queue.append(Text(char))
        self._chain("char", window, codepoint)

    def _push_edge(self, name: str, action: int) -> None:
        if action == glfw.PRESS:
            self._queue.append(Press(name))
        elif action == glfw.RELEASE:
            self._queue.append(Release(name))


class Gamepads:
    """glfw's gamepads (joysticks with a standard SDL mapping), as pad events.

    Connected pads are found at the start and by glfw's joystick callback (hot-plugging;
    pyGLFW does not return the callback set before, so it is not chained: the source holds
    glfw's one joystick callback until closed). :meth:`poll` reads each pad's state once with
    ``glfw.get_gamepad_state`` and returns the connects and disconnects since the last poll,
    then a press or release per button that changed and a ``PadAxes`` where an axis moved.
    """

    def __init__(self) -> None:
        self._queue: list[InputEvent] = []
        self._last: dict[int, tuple[tuple[int, ...], tuple[float, ...]]] = {}
        glfw.set_joystick_callback(self._on_joystick)
        for pad in range(MAX_PADS):
            if glfw.joystick_present(pad):
                self._on_joystick(pad, glfw.CONNECTED)

    def poll(self) -> list[InputEvent]:
        events, self._queue = self._queue, []
        for pad, (buttons, axes) in self._last.items():
            state = glfw.get_gamepad_state(pad)
            if state is None:  # gone: its disconnect comes with the next poll of glfw
                continue
            now = tuple(int(bool(b)) for b in state.buttons[:len(BUTTONS)])
            for name, was, down in zip(BUTTONS, buttons, now, strict=True):
                if down != was:
                    events.append((Press if down else Release)(f"pad{pad}_{name}"))
            moved = tuple(min(1.0, max(-1.0, float(a))) for a in state.axes[:len(AXES)])
            if moved != axes:
                events.append(PadAxes(pad, moved))
            self._last[pad] = (now, moved)
        return events

    def close(self) -> None:
        glfw.set_joystick_callback(_ignore)

    def _on_joystick(self, pad: int, event: int) -> None:
        if event == glfw.CONNECTED and pad not in self._last and glfw.joystick_is_gamepad(pad):
            self._last[pad] = ((0,) * len(BUTTONS), REST_AXES)
            self._queue.append(PadConnect(pad, glfw.get_gamepad_name(pad) or ""))
        elif event == glfw.DISCONNECTED and self._last.pop(pad, None) is not None:
            self._queue.append(PadDisconnect(pad))


def _ignore(*_args: Any) -> None:
    """A callback that does nothing (see :meth:`GlfwSource.close`)."""
