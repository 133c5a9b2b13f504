"""Readable control names ("space", "left", "a", "mouse_left") and their glfw codes.

Every glfw key constant ``KEY_<NAME>`` becomes the control ``"<name>"`` in lower case
(``KEY_LEFT_SHIFT`` -> ``"left_shift"``, ``KEY_KP_0`` -> ``"kp_0"``); mouse buttons are
``mouse_left``, ``mouse_right``, ``mouse_middle`` and ``mouse_4`` .. ``mouse_8``. Keys and buttons
share one name space so that an action can be bound to either.
"""

from __future__ import annotations

import difflib
import reprlib

import glfw
from sinewy.core.errors import SinewyError


class UnknownControlError(SinewyError, ValueError):
    """A key or mouse-button name that is not in :data:`CONTROLS`."""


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
"""Every canonical control name."""

KEY_NAME_OF_CODE: dict[int, str] = {code: name for name, code in KEYS.items()}
BUTTON_NAME_OF_CODE: dict[int, str] = {code: name for name, code in MOUSE_BUTTONS.items()}


def control_name(name: str) -> str:
    """The canonical control for ``name`` (case-insensitive, aliases resolved).

    Raises :class:`UnknownControlError` naming the bad name and the nearest known ones.
    """
    if not isinstance(name, str):
        raise UnknownControlError(f"control name must be a string, got {type(name).__name__}")
    canonical = name.strip().lower()
    canonical = ALIASES.get(canonical, canonical)
    if canonical in CONTROLS:
        return canonical
    near = difflib.get_close_matches(canonical, sorted(CONTROLS | set(ALIASES)), n=3) \
        if len(canonical) <= 64 else []
    hint = f"; did you mean {' or '.join(repr(n) for n in near)}?" if near else ""
    raise UnknownControlError(
        f"unknown key or button {reprlib.repr(name)}{hint} "
        "(keys are glfw names in lower case such as 'space', 'a', 'left_shift', 'f1'; "
        "buttons are 'mouse_left', 'mouse_right', 'mouse_middle', 'mouse_4'..'mouse_8')"
    )
