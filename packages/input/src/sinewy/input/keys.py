"""Readable control names ("space", "left", "a", "mouse_left") and their glfw codes.

Every glfw key constant ``KEY_<NAME>`` becomes the control ``"<name>"`` in lower case
(``KEY_LEFT_SHIFT`` -> ``"left_shift"``, ``KEY_KP_0`` -> ``"kp_0"``); mouse buttons are
``mouse_left``, ``mouse_right``, ``mouse_middle`` and ``mouse_4`` .. ``mouse_8``; gamepad
controls are ``pad_a``, ``pad1_dpad_left``, ``pad_left_x+`` ... (see :mod:`sinewy.input.gamepad`).
Keys, mouse buttons and pad buttons share one name space so that an action can be bound to any.
"""

from __future__ import annotations

import difflib
import reprlib
from collections.abc import Iterable

import glfw
from sinewy.core.errors import SinewyError
from sinewy.input.gamepad import AXES, AXIS_NAMES, GENERIC_BUTTON_NAMES, TRIGGERS, pad_control


class UnknownControlError(SinewyError, ValueError):
    """A key, mouse-button or gamepad control name that is not known."""


def _key_table() -> dict[str, int]:
    table = {}
    for attr in dir(glfw):
        if attr.startswith("KEY_") and attr not in ("KEY_UNKNOWN", "KEY_LAST"):
            table[attr[4:].lower()] = getattr(glfw, attr)
    return table


KEYS: dict[str, int] = _key_table()
"""Key name -> glfw key code."""

MOUSE_BUTTONS: dict[str, int] = {
    "mouse_left": glfw.MOUSE_BUTTON_LEFT,
    "mouse_right": glfw.MOUSE_BUTTON_RIGHT,
    "mouse_middle": glfw.MOUSE_BUTTON_MIDDLE,
    **{f"mouse_{n}": getattr(glfw, f"MOUSE_BUTTON_{n}") for n in range(4, 9)},
}
"""Mouse-button name -> glfw button code."""

ALIASES: dict[str, str] = {"esc": "escape", "return": "enter", "ctrl": "left_control"}
"""Extra spellings accepted by :func:`control_name`; they resolve to the canonical name."""

CONTROLS: frozenset[str] = frozenset(KEYS) | frozenset(MOUSE_BUTTONS)
"""Every canonical key and mouse-button name (pad controls follow the pattern of
:func:`sinewy.input.gamepad.pad_control`)."""

KEY_NAME_OF_CODE: dict[int, str] = {code: name for name, code in KEYS.items()}
BUTTON_NAME_OF_CODE: dict[int, str] = {code: name for name, code in MOUSE_BUTTONS.items()}


def control_name(name: str) -> str:
    """The canonical control for ``name`` (case-insensitive, aliases resolved): a key, a mouse
    button or a pad button (``pad_a``, ``pad_left_x+``, ``pad_right_trigger``).

    Raises :class:`UnknownControlError` naming the bad name and the nearest known ones.
    """
    canonical = _canonical(name)
    canonical = ALIASES.get(canonical, canonical)
    if canonical in CONTROLS:
        return canonical
    pad = pad_control(canonical)
    if pad is not None:
        if pad.part in AXES and pad.part not in TRIGGERS:
            raise UnknownControlError(
                f"{reprlib.repr(name)} is a stick axis: read it through an axis action "
                f"([axes]), or bind it as a button with a direction, '{canonical}+' or "
                f"'{canonical}-'"
            )
        return canonical
    raise UnknownControlError(
        f"unknown key or button {reprlib.repr(name)}"
        f"{_hint(canonical, CONTROLS | set(ALIASES) | set(GENERIC_BUTTON_NAMES))} "
        "(keys are glfw names in lower case such as 'space', 'a', 'left_shift', 'f1'; "
        "buttons are 'mouse_left', 'mouse_right', 'mouse_middle', 'mouse_4'..'mouse_8'; "
        "gamepad buttons 'pad_a', 'pad_dpad_left', 'pad_left_x+', 'pad_left_trigger'...; 'pad1_a' "
        "for pad 1 of 0..15)"
    )


def axis_name(name: str) -> str:
    """The canonical gamepad axis for ``name`` (``pad_left_x``, ``pad1_right_trigger``...).

    Raises :class:`UnknownControlError` naming the bad name and the nearest axes.
    """
    canonical = _canonical(name)
    pad = pad_control(canonical)
    if pad is not None and pad.part in AXES:
        return canonical
    raise UnknownControlError(
        f"unknown gamepad axis {reprlib.repr(name)}{_hint(canonical, AXIS_NAMES)} (axes are "
        f"{', '.join(map(repr, AXIS_NAMES))}, or 'pad1_left_x' for pad 1)"
    )


def _canonical(name: object) -> str:
    if not isinstance(name, str):
        raise UnknownControlError(f"control name must be a string, got {type(name).__name__}")
    return name.strip().lower()


def _hint(name: str, names: Iterable[str]) -> str:
    near = difflib.get_close_matches(name, sorted(names), n=3) if len(name) <= 64 else []
    return f"; did you mean {' or '.join(repr(n) for n in near)}?" if near else ""
