"""Control names: glfw constants mapped to readable names, clear errors for unknown ones."""

import glfw
import pytest
from sinewy.input.keys import (
    BUTTON_NAME_OF_CODE,
    CONTROLS,
    KEY_NAME_OF_CODE,
    KEYS,
    MOUSE_BUTTONS,
    UnknownControlError,
    control_name,
)


def test_common_names_map_to_glfw_codes():
    assert KEYS["space"] == glfw.KEY_SPACE
    assert KEYS["a"] == glfw.KEY_A
    assert KEYS["left"] == glfw.KEY_LEFT
    assert KEYS["escape"] == glfw.KEY_ESCAPE
    assert KEYS["left_shift"] == glfw.KEY_LEFT_SHIFT
    assert KEYS["kp_0"] == glfw.KEY_KP_0
    assert KEYS["f12"] == glfw.KEY_F12
    assert MOUSE_BUTTONS["mouse_left"] == glfw.MOUSE_BUTTON_LEFT
    assert MOUSE_BUTTONS["mouse_right"] == glfw.MOUSE_BUTTON_RIGHT
    assert MOUSE_BUTTONS["mouse_middle"] == glfw.MOUSE_BUTTON_MIDDLE
    assert MOUSE_BUTTONS["mouse_8"] == glfw.MOUSE_BUTTON_8


def test_every_glfw_key_has_exactly_one_name():
    codes = {getattr(glfw, a) for a in dir(glfw) if a.startswith("KEY_")} - {glfw.KEY_UNKNOWN}
    assert set(KEY_NAME_OF_CODE) == codes
    assert len(KEY_NAME_OF_CODE) == len(KEYS)
    assert set(BUTTON_NAME_OF_CODE) == set(range(8))
    assert "unknown" not in CONTROLS and "last" not in CONTROLS


@pytest.mark.parametrize(
    ("given", "canonical"),
    [("space", "space"), ("Space", "space"), (" ESCAPE ", "escape"), ("esc", "escape"),
     ("return", "enter"), ("Mouse_Left", "mouse_left")],
)
def test_control_name_normalises(given, canonical):
    assert control_name(given) == canonical


def test_unknown_name_suggests_the_nearest():
    with pytest.raises(UnknownControlError, match=r"unknown key or button 'spcae'.*'space'"):
        control_name("spcae")
    with pytest.raises(UnknownControlError, match="mouse_left"):
        control_name("mouse_lft")


def test_non_string_name_is_rejected():
    with pytest.raises(UnknownControlError, match="must be a string, got int"):
        control_name(32)
