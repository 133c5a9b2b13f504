"""Gamepads: their control names, settings and dead zones, in glfw's standard (SDL) layout.

A pad's controls share the one control name space of keys and mouse buttons:

- buttons ``pad_a`` .. ``pad_dpad_left`` (:data:`BUTTONS`, glfw's order);
- axes ``pad_left_x`` .. ``pad_right_trigger`` (:data:`AXES`) are analogue values, read by
  axis actions; as buttons a stick axis is ``pad_left_x+`` / ``pad_left_x-`` and a trigger
  ``pad_left_trigger``, down past ``trigger_threshold`` (after the dead zone).

``pad_...`` names the active pad (``GamepadSettings.pad``, or the earliest connected of those
still connected); ``pad0_...`` .. ``pad15_...`` name one pad by glfw joystick index. Sticks are
in glfw's directions: x right, y *down* (pushing a stick up gives ``-1``); triggers read 0 at
rest and 1 pulled fully (glfw gives -1 .. 1).
"""

from __future__ import annotations

import difflib
import math
import re
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass

from sinewy.core.errors import SinewyError

BUTTONS: tuple[str, ...] = (
    "a", "b", "x", "y", "left_bumper", "right_bumper", "back", "start", "guide", "left_thumb",
    "right_thumb", "dpad_up", "dpad_right", "dpad_down", "dpad_left",
)
"""Gamepad button names, indexed as glfw's ``GLFWgamepadstate.buttons``."""

AXES: tuple[str, ...] = ("left_x", "left_y", "right_x", "right_y", "left_trigger", "right_trigger")
"""Gamepad axis names, indexed as glfw's ``GLFWgamepadstate.axes``."""

STICKS: dict[str, tuple[int, int]] = {"left": (0, 1), "right": (2, 3)}
"""Each stick's (x, y) axis indices."""

TRIGGERS: tuple[str, ...] = ("left_trigger", "right_trigger")

REST_AXES: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, -1.0, -1.0)
"""The raw axes of a pad at rest: sticks centred, triggers released (glfw gives them -1)."""

#: Pads glfw can report: joystick indices 0 .. 15.
MAX_PADS = 16

AXIS_BUTTONS: tuple[str, ...] = tuple(
    [f"{axis}{sign}" for axis in AXES if axis not in TRIGGERS for sign in "+-"] + list(TRIGGERS)
)
"""An axis used as a button: a stick direction, or a trigger."""

_NAME = re.compile(r"pad(\d{0,2})_(.+)")


@dataclass(frozen=True, slots=True)
class PadControl:
    """A parsed pad control name: ``pad`` (None for the active pad) and ``part`` ("a",
    "left_x+", ...)."""

    pad: int | None
    part: str

    @property
    def name(self) -> str:
        return f"pad{'' if self.pad is None else self.pad}_{self.part}"


def pad_control(name: str) -> PadControl | None:
    """The pad control ``name`` is (any button, axis or axis button), or None when it names no
    pad control (it may still be a key)."""
    match = _NAME.fullmatch(name)
    if match is None:
        return None
    index, part = match.groups()
    if index and (int(index) >= MAX_PADS or index != str(int(index))):
        return None
    if part not in BUTTONS and part not in AXES and part not in AXIS_BUTTONS:
        return None
    return PadControl(int(index) if index else None, part)


GENERIC_BUTTON_NAMES: tuple[str, ...] = tuple(
    f"pad_{part}" for part in BUTTONS + AXIS_BUTTONS
)
"""Every button-like pad control of the active pad (for suggestions)."""

AXIS_NAMES: tuple[str, ...] = tuple(f"pad_{axis}" for axis in AXES)
"""Every axis of the active pad (for suggestions)."""


class GamepadSettingError(SinewyError, ValueError):
    """A ``[gamepad]`` setting that is not valid (the caller adds the file)."""


@dataclass(frozen=True, slots=True)
class GamepadSettings:
    """How pads are read. ``dead_zone``: sticks read 0 within this radius (radial) and triggers
    below this value, and the rest is rescaled to start at 0; ``trigger_threshold``: an axis used
    as a button is down from this value (after the dead zone); ``pad``: the joystick index that
    ``pad_...`` names read, or None for the earliest connected one still connected."""

    dead_zone: float = 0.15
    trigger_threshold: float = 0.5
    pad: int | None = None

    def __post_init__(self) -> None:
        if not (_is_number(self.dead_zone) and 0 <= self.dead_zone < 1):
            raise GamepadSettingError(
                "dead_zone: expected a number from 0 to below 1, got "
                f"{reprlib.repr(self.dead_zone)}"
            )
        if not (_is_number(self.trigger_threshold) and 0 < self.trigger_threshold <= 1):
            raise GamepadSettingError(
                "trigger_threshold: expected a number above 0 and at most 1, got "
                f"{reprlib.repr(self.trigger_threshold)}"
            )
        if self.pad is not None and not (_is_int(self.pad) and 0 <= self.pad < MAX_PADS):
            raise GamepadSettingError(
                f"pad: expected a joystick index from 0 to {MAX_PADS - 1}, got "
                f"{reprlib.repr(self.pad)}"
            )


def check_settings(table: object) -> dict[str, object]:
    """Check a ``[gamepad]`` table's keys and values; returns the settings it gives."""
    if not isinstance(table, Mapping):
        raise GamepadSettingError(f"expected a table of settings, got {type(table).__name__}")
    known = ("dead_zone", "trigger_threshold", "pad")
    for key in table:
        if key not in known:
            near = difflib.get_close_matches(str(key), known, n=1) if len(str(key)) <= 64 else []
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise GamepadSettingError(
                f"unknown setting {reprlib.repr(key)}{hint} (settings: {', '.join(known)})"
            )
    GamepadSettings(**dict(table))  # each value checked
    return dict(table)


def stick(x: float, y: float, dead_zone: float) -> tuple[float, float]:
    """A stick's raw (x, y) with a radial dead zone: 0 within ``dead_zone`` of the centre, then
    the length rescaled from the edge of the dead zone (0) to 1 (clamped), the direction kept."""
    length = math.hypot(x, y)
    if length <= dead_zone:
        return 0.0, 0.0
    scale = min(1.0, (length - dead_zone) / (1.0 - dead_zone)) / length
    return x * scale, y * scale


def trigger(raw: float, dead_zone: float) -> float:
    """A trigger's raw glfw value (-1 at rest .. 1) as 0 .. 1, 0 up to ``dead_zone``."""
    pulled = (raw + 1.0) / 2.0
    if pulled <= dead_zone:
        return 0.0
    return min(1.0, (pulled - dead_zone) / (1.0 - dead_zone))


def axis_values(raw: tuple[float, ...], dead_zone: float) -> dict[str, float]:
    """Every axis of a pad's raw glfw axes (six values), dead zones applied."""
    values = {}
    for name, (ix, iy) in STICKS.items():
        values[f"{name}_x"], values[f"{name}_y"] = stick(raw[ix], raw[iy], dead_zone)
    for name in TRIGGERS:
        values[name] = trigger(raw[AXES.index(name)], dead_zone)
    return values


def axis_buttons(values: Mapping[str, float], threshold: float) -> set[str]:
    """The axis buttons down for a pad's axis ``values``: past ``threshold``."""
    down = set()
    for axis, value in values.items():
        if axis in TRIGGERS:
            if value >= threshold:
                down.add(axis)
        elif value >= threshold:
            down.add(f"{axis}+")
        elif value <= -threshold:
            down.add(f"{axis}-")
    return down


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
