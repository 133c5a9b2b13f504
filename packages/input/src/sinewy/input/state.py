"""Per-frame keyboard and mouse state (the :class:`InputState` resource).

Each frame the input system calls :meth:`InputState.begin_frame`, then applies that frame's
events in order. ``pressed`` and ``released`` are edges, true for exactly the frame in which the
event arrived; ``held`` is the level. A press and a release within one frame (a quick tap) give
both edges and leave the control up, so no tap is lost.

UPDATE runs 0..n fixed steps a frame on a real clock, so a frame edge read in UPDATE can be seen
twice or never. ``step_pressed`` and ``step_released`` are the edges for UPDATE systems: each is
true in exactly one fixed step, the first one after the event (edges of frames that ran no step
wait for the next step). They need ``step_count`` (the App's steps so far, ``lambda:
app.time.step``); without it every frame counts as one step.
"""

from __future__ import annotations

from collections.abc import Callable

from sinewy.input.events import CursorMove, InputEvent, Press, Release, Scroll, Text
from sinewy.input.keys import control_name


class InputState:
    """Keys and mouse buttons (by control name), cursor, scroll and text of the current frame."""

    def __init__(self, step_count: Callable[[], int] | None = None) -> None:
        self.frame: int = -1
        """Index of the current input frame (0 for the first; -1 before any)."""
        self.cursor: tuple[float, float] = (0.0, 0.0)
        """Cursor position in window coordinates (origin top left, y down)."""
        self.cursor_delta: tuple[float, float] = (0.0, 0.0)
        """How far the cursor moved since the previous frame."""
        self.scroll: tuple[float, float] = (0.0, 0.0)
        """Scroll offset summed over this frame's events."""
        self.text: str = ""
        """Characters typed this frame."""
        self._held: set[str] = set()
        self._held_before: frozenset[str] = frozenset()
        self._pressed: set[str] = set()
        self._released: set[str] = set()
        self._cursor_before = self.cursor
        self._step_count = step_count
        self._frame_step: int | None = None
        self._step_pressed: set[str] = set()
        self._step_released: set[str] = set()
        self._held_before_step: frozenset[str] = frozenset()

    def begin_frame(self) -> None:
        """Start the next frame: clear the edges, scroll and text of the previous one."""
        self.frame += 1
        step = self._step_count() if self._step_count is not None else None
        if step is None or step != self._frame_step:  # a step ran since: it saw those edges
            self._step_pressed.clear()
            self._step_released.clear()
            self._held_before_step = frozenset(self._held)
        self._frame_step = step
        self._held_before = frozenset(self._held)
        self._pressed.clear()
        self._released.clear()
        self._cursor_before = self.cursor
        self.cursor_delta = (0.0, 0.0)
        self.scroll = (0.0, 0.0)
        self.text = ""

    def apply(self, event: InputEvent) -> None:
        """Apply one event to the current frame."""
        match event:
            case Press(control):
                if control not in self._held:
                    self._held.add(control)
                    self._pressed.add(control)
                    self._step_pressed.add(control)
            case Release(control):
                if control in self._held:
                    self._held.discard(control)
                    self._released.add(control)
                    self._step_released.add(control)
            case CursorMove(x, y):
                self.cursor = (x, y)
                self.cursor_delta = (x - self._cursor_before[0], y - self._cursor_before[1])
            case Scroll(dx, dy):
                self.scroll = (self.scroll[0] + dx, self.scroll[1] + dy)
            case Text(text):
                self.text += text
            case _:
                raise TypeError(f"not an input event: {event!r}")

    def pressed(self, control: str) -> bool:
        """True in the frame in which ``control`` (e.g. ``"space"``, ``"mouse_left"``) went down."""
        return control_name(control) in self._pressed

    def held(self, control: str) -> bool:
        """True while ``control`` is down (from its press frame up to before its release frame)."""
        return control_name(control) in self._held

    def released(self, control: str) -> bool:
        """True in the frame in which ``control`` went up."""
        return control_name(control) in self._released

    def held_before(self, control: str) -> bool:
        """True when ``control`` was down at the end of the previous frame."""
        return control_name(control) in self._held_before

    def step_pressed(self, control: str) -> bool:
        """For UPDATE: true in the first fixed step after ``control`` went down."""
        return self._first_step() and control_name(control) in self._step_pressed

    def step_released(self, control: str) -> bool:
        """For UPDATE: true in the first fixed step after ``control`` went up."""
        return self._first_step() and control_name(control) in self._step_released

    def held_before_step(self, control: str) -> bool:
        """True when ``control`` was down when the previous fixed step ran."""
        return control_name(control) in self._held_before_step

    def _first_step(self) -> bool:
        return self._step_count is None or self._step_count() == self._frame_step

    @property
    def held_controls(self) -> frozenset[str]:
        """Every control down now."""
        return frozenset(self._held)

    @property
    def pressed_controls(self) -> frozenset[str]:
        """Every control that went down this frame (e.g. for "press a key to bind")."""
        return frozenset(self._pressed)

    @property
    def released_controls(self) -> frozenset[str]:
        """Every control that went up this frame."""
        return frozenset(self._released)

    def snapshot(self) -> tuple:
        """A comparable value of the whole state (for tests and replay checks)."""
        return (
            self.frame,
            tuple(sorted(self._held)),
            tuple(sorted(self._pressed)),
            tuple(sorted(self._released)),
            self.cursor,
            self.cursor_delta,
            self.scroll,
            self.text,
        )
