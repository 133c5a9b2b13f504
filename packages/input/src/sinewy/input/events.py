"""Input events: what a source delivers for a frame and what a recording stores.

A timed event is ``(frame, event)``; its JSON form is one object with ``frame`` and exactly one
of ``press``, ``release`` (a control name), ``cursor`` ([x, y] in window coordinates),
``scroll`` ([dx, dy]) or ``text`` (typed characters), e.g. ``{"frame": 3, "press": "space"}``.
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass
from typing import Any

from sinewy.core.errors import SinewyError
from sinewy.input.keys import UnknownControlError, control_name


@dataclass(frozen=True, slots=True)
class Press:
    """A key or mouse button went down (``control`` is checked and made canonical)."""

    control: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "control", control_name(self.control))


@dataclass(frozen=True, slots=True)
class Release:
    """A key or mouse button went up (``control`` is checked and made canonical)."""

    control: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "control", control_name(self.control))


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


InputEvent = Press | Release | CursorMove | Scroll | Text
TimedEvent = tuple[int, InputEvent]

_KINDS = ("press", "release", "cursor", "scroll", "text")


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


def _pair(value: Any, field: str, where: str) -> tuple[float, float]:
    if isinstance(value, list) and len(value) == 2:
        x, y = value  # exact types: a bool is no number here
        if type(x) in _NUMBERS and type(y) in _NUMBERS and math.isfinite(x) and math.isfinite(y):
            return float(x), float(y)
    raise EventFormatError(
        f"{where}: field {field!r} must be [x, y] finite numbers, got {reprlib.repr(value)}"
    )


_NUMBERS = (int, float)
