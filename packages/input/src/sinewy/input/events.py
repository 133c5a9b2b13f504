"""Input events: what a source delivers for a frame and what a recording stores.

A timed event is ``(frame, event)``; its JSON form is one object with ``frame`` and exactly one
of ``press``, ``release`` (a control name), ``cursor`` ([x, y] in window coordinates),
``scroll`` ([dx, dy]) or ``text`` (typed characters), e.g. ``{"frame": 3, "press": "space"}``.
Gamepad events name their pad (a glfw joystick index) and exactly one of ``connect`` (the pad's
name), ``disconnect`` (``true``) or ``axes`` (its six raw axes, -1 .. 1, glfw's order):
``{"frame": 0, "pad": 0, "connect": "Xbox Controller"}``, ``{"frame": 4, "pad": 0, "axes":
[0.5, 0.0, 0.0, 0.0, -1.0, -1.0]}``. Pad buttons are presses and releases (``pad0_a``).
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass
from typing import Any

from sinewy.core.errors import SinewyError
from sinewy.input.gamepad import AXES, AXIS_BUTTONS, MAX_PADS, pad_control
from sinewy.input.keys import UnknownControlError, control_name


def _event_control(name: str) -> str:
    control = control_name(name)
    pad = pad_control(control)
    if pad is not None and pad.part in AXIS_BUTTONS:
        raise UnknownControlError(
            f"{control!r} follows its pad's axes (a pad 'axes' event); it is not pressed itself"
        )
    return control


@dataclass(frozen=True, slots=True)
class Press:
    """A key, mouse button or pad button went down (``control`` is checked and made canonical;
    ``pad_a`` is the active pad's)."""

    control: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "control", _event_control(self.control))


@dataclass(frozen=True, slots=True)
class Release:
    """A key, mouse button or pad button went up (``control`` is checked and made canonical)."""

    control: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "control", _event_control(self.control))


@dataclass(frozen=True, slots=True)
class CursorMove:
    """The cursor is now at ``(x, y)`` (window coordinates, origin top left, y down)."""

    x: float
    y: float


@dataclass(frozen=True, slots=True)
class Scroll:
    """The wheel or touchpad scrolled by ``(dx, dy)``."""

    dx: float
    dy: float


@dataclass(frozen=True, slots=True)
class Text:
    """Characters typed (text input, after keyboard layout and dead keys)."""

    text: str


@dataclass(frozen=True, slots=True)
class PadConnect:
    """Gamepad ``pad`` (a glfw joystick index) was connected; ``name`` is glfw's name for it."""

    pad: int
    name: str = ""


@dataclass(frozen=True, slots=True)
class PadDisconnect:
    """Gamepad ``pad`` was disconnected: its buttons go up, its axes to rest."""

    pad: int


@dataclass(frozen=True, slots=True)
class PadAxes:
    """Gamepad ``pad``'s six raw axes now (glfw's order and range, -1 .. 1; no dead zone)."""

    pad: int
    axes: tuple[float, ...]


InputEvent = Press | Release | CursorMove | Scroll | Text | PadConnect | PadDisconnect | PadAxes
TimedEvent = tuple[int, InputEvent]

_KINDS = ("press", "release", "cursor", "scroll", "text")
_PAD_KINDS = ("connect", "disconnect", "axes")


class EventFormatError(SinewyError, ValueError):
    """An invalid timed event in JSON form; the message says where and what was expected."""


def event_to_json(frame: int, event: InputEvent) -> dict[str, Any]:
    """The JSON object of one timed event."""
    match event:
        case Press(control):
            return {"frame": frame, "press": control}
        case Release(control):
            return {"frame": frame, "release": control}
        case CursorMove(x, y):
            return {"frame": frame, "cursor": [x, y]}
        case Scroll(dx, dy):
            return {"frame": frame, "scroll": [dx, dy]}
        case Text(text):
            return {"frame": frame, "text": text}
        case PadConnect(pad, name):
            return {"frame": frame, "pad": pad, "connect": name}
        case PadDisconnect(pad):
            return {"frame": frame, "pad": pad, "disconnect": True}
        case PadAxes(pad, axes):
            return {"frame": frame, "pad": pad, "axes": list(axes)}
    raise TypeError(f"not an input event: {event!r}")


def event_from_json(obj: Any, where: str) -> TimedEvent:
    """Parse one timed event; ``where`` (e.g. ``"file.jsonl:4"``) starts every error message."""
    if not isinstance(obj, dict):
        raise EventFormatError(f"{where}: expected a JSON object, got {type(obj).__name__}")
    frame = obj.get("frame")
    if isinstance(frame, bool) or not isinstance(frame, int) or frame < 0:
        raise EventFormatError(
            f"{where}: field 'frame' must be an integer >= 0, got {reprlib.repr(frame)}"
        )
    if "pad" in obj:
        return frame, _pad_event(obj, where)
    kinds = [k for k in obj if k != "frame"]
    if len(kinds) != 1 or kinds[0] not in _KINDS:
        raise EventFormatError(
            f"{where}: expected 'frame' and exactly one of {', '.join(_KINDS)}; "
            f"got keys {reprlib.repr(list(obj))}"
        )
    kind = kinds[0]
    value = obj[kind]
    if kind in ("press", "release"):
        try:
            return frame, (Press(value) if kind == "press" else Release(value))
        except UnknownControlError as exc:
            raise EventFormatError(f"{where}: field {kind!r}: {exc}") from None
    if kind == "text":
        if not isinstance(value, str) or not value:
            raise EventFormatError(f"{where}: field 'text' must be a non-empty string")
        return frame, Text(value)
    x, y = _pair(value, kind, where)
    return frame, (CursorMove(x, y) if kind == "cursor" else Scroll(x, y))


def _pad_event(obj: dict, where: str) -> PadConnect | PadDisconnect | PadAxes:
    pad = obj["pad"]
    if type(pad) is not int or not 0 <= pad < MAX_PADS:
        raise EventFormatError(
            f"{where}: field 'pad' must be a joystick index from 0 to {MAX_PADS - 1}, got "
            f"{reprlib.repr(pad)}"
        )
    kinds = [k for k in obj if k not in ("frame", "pad")]
    if len(kinds) != 1 or kinds[0] not in _PAD_KINDS:
        raise EventFormatError(
            f"{where}: a pad event has 'frame', 'pad' and exactly one of "
            f"{', '.join(_PAD_KINDS)}; got keys {reprlib.repr(list(obj))}"
        )
    kind = kinds[0]
    value = obj[kind]
    if kind == "connect":
        if not isinstance(value, str):
            raise EventFormatError(f"{where}: field 'connect' must be the pad's name, a string")
        return PadConnect(pad, value)
    if kind == "disconnect":
        if value is not True:
            raise EventFormatError(f"{where}: field 'disconnect' must be true")
        return PadDisconnect(pad)
    if not (isinstance(value, list) and len(value) == len(AXES) and all(
            type(v) in _NUMBERS and -1.0 <= v <= 1.0 for v in value)):
        raise EventFormatError(
            f"{where}: field 'axes' must be {len(AXES)} numbers from -1 to 1 ({', '.join(AXES)}),"
            f" got {reprlib.repr(value)}"
        )
    return PadAxes(pad, tuple(float(v) for v in value))


def _pair(value: Any, field: str, where: str) -> tuple[float, float]:
    if isinstance(value, list) and len(value) == 2:
        x, y = value  # exact types: a bool is no number here
        if type(x) in _NUMBERS and type(y) in _NUMBERS and math.isfinite(x) and math.isfinite(y):
            return float(x), float(y)
    raise EventFormatError(
        f"{where}: field {field!r} must be [x, y] finite numbers, got {reprlib.repr(value)}"
    )


_NUMBERS = (int, float)
