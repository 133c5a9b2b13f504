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

Gamepads (see :mod:`sinewy.input.gamepad`): ``pad0_a`` is pad 0's button and ``pad_a`` the
active pad's, a control of its own that follows the active pad's (a press of ``pad_a`` presses
the active pad's ``a``; with none connected, the chosen pad's or pad 0's). Axis buttons
(``pad0_left_x+``) go down and up as the pad's axes cross the trigger threshold. A pad event
for a pad not connected connects it first; a disconnect releases its buttons.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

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
)
from sinewy.input.gamepad import (
    AXIS_BUTTONS,
    REST_AXES,
    GamepadSettings,
    PadControl,
    axis_buttons,
    axis_values,
    pad_control,
)
from sinewy.input.keys import axis_name, control_name


@dataclass
class Pad:
    """A connected gamepad: glfw's ``name`` for it and its raw ``axes`` now."""

    name: str = ""
    axes: tuple[float, ...] = REST_AXES
    values: dict[str, float] = field(default_factory=dict)
    """Its axes with the dead zones applied, by axis name."""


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
        self.pads: dict[int, Pad] = {}
        """The connected gamepads by joystick index, in the order they connected."""
        self._gamepad = GamepadSettings()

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
            case Press(control) | Release(control) if pad_control(control) is not None:
                self._pad_button(control, isinstance(event, Press))
            case Press(control):
                self._set(control, True)
            case Release(control):
                self._set(control, False)
            case CursorMove(x, y):
                self.cursor = (x, y)
                self.cursor_delta = (x - self._cursor_before[0], y - self._cursor_before[1])
            case Scroll(dx, dy):
                self.scroll = (self.scroll[0] + dx, self.scroll[1] + dy)
            case Text(text):
                self.text += text
            case PadConnect(pad, name):
                self._connect(pad).name = name
                self._follow_active()
            case PadDisconnect(pad):
                if self.pads.pop(pad, None) is not None:
                    for control in [c for c in self._held if c.startswith(f"pad{pad}_")]:
                        self._set(control, False)
                    self._follow_active()
            case PadAxes(pad, axes):
                self._connect(pad).axes = axes
                self._update_axes(pad)
                self._follow_active()
            case _:
                raise TypeError(f"not an input event: {event!r}")

    def _set(self, control: str, down: bool) -> None:
        if down and control not in self._held:
            self._held.add(control)
            self._pressed.add(control)
            self._step_pressed.add(control)
        elif not down and control in self._held:
            self._held.discard(control)
            self._released.add(control)
            self._step_released.add(control)

    # -- gamepads

    @property
    def gamepad(self) -> GamepadSettings:
        """Dead zone, trigger threshold and active pad (set with :meth:`configure_gamepad`)."""
        return self._gamepad

    def configure_gamepad(self, settings: GamepadSettings) -> None:
        """Read pads with ``settings`` from now on (axis buttons and ``pad_...`` follow)."""
        self._gamepad = settings
        for pad in self.pads:
            self._update_axes(pad)
        self._follow_active()

    @property
    def active_pad(self) -> int | None:
        """The pad that ``pad_...`` controls read: ``gamepad.pad`` when it is connected, else
        (with no ``gamepad.pad``) the earliest connected pad still connected; None when none."""
        wanted = self._gamepad.pad
        if wanted is not None:
            return wanted if wanted in self.pads else None
        return next(iter(self.pads), None)

    def axis(self, name: str) -> float:
        """A gamepad axis (``pad_left_x``, ``pad1_right_trigger``) with its dead zone: sticks
        -1 .. 1 (y down), triggers 0 .. 1; 0 when its pad is not connected."""
        control = pad_control(axis_name(name))
        pad = self.active_pad if control.pad is None else control.pad
        return self.pads[pad].values[control.part] if pad in self.pads else 0.0

    def _connect(self, pad: int) -> Pad:
        if pad not in self.pads:
            self.pads[pad] = Pad()
            self._update_axes(pad)
        return self.pads[pad]

    def _pad_button(self, control: str, down: bool) -> None:
        parsed = pad_control(control)
        pad = parsed.pad
        if pad is None:  # the active pad's; else the chosen one's, or pad 0
            pad = self.active_pad
            if pad is None:
                pad = 0 if self._gamepad.pad is None else self._gamepad.pad
        self._connect(pad)
        self._set(PadControl(pad, parsed.part).name, down)
        self._follow_active()

    def _update_axes(self, pad: int) -> None:
        state = self.pads[pad]
        state.values = axis_values(state.axes, self._gamepad.dead_zone)
        down = axis_buttons(state.values, self._gamepad.trigger_threshold)
        for part in AXIS_BUTTONS:
            self._set(f"pad{pad}_{part}", part in down)

    def _follow_active(self) -> None:
        """Make the ``pad_...`` controls those of the active pad."""
        active = self.active_pad
        prefix = f"pad{active}_"
        wanted = {"pad_" + c.removeprefix(prefix) for c in self._held if c.startswith(prefix)} \
            if active is not None else set()
        for control in [c for c in self._held if c.startswith("pad_") and c not in wanted]:
            self._set(control, False)
        for control in sorted(wanted):
            self._set(control, True)

    # -- queries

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
            tuple((pad, state.name, state.axes) for pad, state in self.pads.items()),
        )
