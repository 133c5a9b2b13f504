"""Action maps: several bindings per action, run-time rebinding, axis, and file loading errors."""

import json
import re

import pytest
from sinewy.input.actions import (
    ActionMapError,
    Actions,
    UnknownActionError,
    load_action_map,
)
from sinewy.input.events import Press, Release
from sinewy.input.state import InputState


def step(state, *events):
    state.begin_frame()
    for event in events:
        state.apply(event)


@pytest.fixture
def actions():
    state = InputState()
    return Actions(state, {"fire": ["space", "mouse_left"], "left": ["a", "left"], "right": "d"})


def test_any_binding_drives_the_action(actions):
    state = actions.state
    step(state, Press("mouse_left"))
    assert actions.pressed("fire") and actions.held("fire") and not actions.released("fire")
    step(state)
    assert not actions.pressed("fire") and actions.held("fire")
    step(state, Release("mouse_left"))
    assert actions.released("fire") and not actions.held("fire")


def test_second_binding_while_first_is_held_is_no_new_press(actions):
    state = actions.state
    step(state, Press("space"))
    step(state, Press("mouse_left"))
    assert actions.held("fire") and not actions.pressed("fire")
    step(state, Release("space"))
    assert actions.held("fire") and not actions.released("fire")
    step(state, Release("mouse_left"))
    assert actions.released("fire") and not actions.held("fire")


def test_tap_within_a_frame_is_pressed_and_released(actions):
    step(actions.state, Press("space"), Release("space"))
    assert actions.pressed("fire") and actions.released("fire") and not actions.held("fire")


def test_axis(actions):
    state = actions.state
    step(state)
    assert actions.axis("left", "right") == 0.0
    step(state, Press("left"))
    assert actions.axis("left", "right") == -1.0
    step(state, Press("d"))
    assert actions.axis("left", "right") == 0.0
    step(state, Release("left"))
    assert actions.axis("left", "right") == 1.0


def test_rebind_unbind_and_remove_at_run_time(actions):
    state = actions.state
    actions.rebind("fire", "enter")
    assert actions.bindings("fire") == ("enter",)
    step(state, Press("space"))
    assert not actions.held("fire")
    step(state, Press("return"))
    assert actions.pressed("fire")
    actions.bind("fire", "space", "Space", "f")
    assert actions.bindings("fire") == ("enter", "space", "f")
    actions.unbind("fire", "enter")
    assert actions.bindings("fire") == ("space", "f")
    actions.unbind("fire")
    assert actions.bindings("fire") == () and not actions.held("fire")
    actions.remove("fire")
    assert "fire" not in actions.names
    with pytest.raises(UnknownActionError, match="unknown action 'fire'"):
        actions.held("fire")


def test_unknown_action_lists_the_defined_ones(actions):
    with pytest.raises(UnknownActionError, match=r"'frie' \(defined: 'fire', 'left', 'right'\)"):
        actions.pressed("frie")


def test_bad_key_in_bind_names_the_action_and_key(actions):
    with pytest.raises(ActionMapError, match=r"action 'jump': unknown key or button 'spcae'"):
        actions.bind("jump", "spcae")
    assert "jump" not in actions.names


def test_load_toml_and_json(tmp_path, actions):
    toml = tmp_path / "keys.toml"
    toml.write_text('[actions]\nfire = ["f", "mouse_right"]\njump = "space"\n')
    assert load_action_map(toml).actions == {"fire": ("f", "mouse_right"), "jump": ("space",)}
    actions.bind("jump", "j")  # the game declares it; the file rebinds it
    actions.load(toml)
    assert actions.bindings("jump") == ("space",)
    assert actions.bindings("fire") == ("f", "mouse_right")
    assert actions.bindings("left") == ("a", "left")
    js = tmp_path / "keys.json"
    js.write_text(json.dumps({"actions": {"up": ["w", "UP"]}}))
    assert load_action_map(js).actions == {"up": ("w", "up")}


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("bad.toml", '[actions]\nfire = ["space", "spcae"]\n',
         r"bad\.toml: action 'fire': unknown key or button 'spcae'; did you mean 'space'"),
        ("bad.json", '{"actions": {"jump": ["mouse_lfet"]}}',
         r"bad\.json: action 'jump': unknown key or button 'mouse_lfet'"),
        ("syntax.toml", "[actions\nfire = 1\n", r"syntax\.toml: not valid TOML"),
        ("syntax.json", '{"actions": ', r"syntax\.json: not valid JSON"),
        ("none.toml", 'fire = ["space"]\n', r"none\.toml: expected a top-level table 'actions'"),
        ("extra.toml", "[actions]\n[axis]\n", r"extra\.toml: unknown top-level keys \['axis'\]"),
        ("type.toml", "[actions]\nfire = 3\n",
         r"type\.toml: action 'fire': expected a key name or a list of key names, got 3"),
        ("table.json", '{"actions": ["space"]}', r"table\.json: expected a table of actions"),
        ("keys.yaml", "actions: {}", r"keys\.yaml: action maps are \.toml or \.json files"),
    ],
)
def test_file_errors_name_file_action_and_key(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ActionMapError, match=message):
        load_action_map(path)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ActionMapError, match=r"missing\.toml: cannot read action map"):
        load_action_map(tmp_path / "missing.toml")


def test_a_file_rebinds_declared_actions_only(tmp_path, actions):
    """The game declares its actions; a file may only rebind them: a misspelt name is an
    error with the nearest declared one, and nothing is rebound."""
    keys = tmp_path / "keys.toml"
    keys.write_text('[actions]\nfire = "f"\nlefft = ["a"]\n')
    with pytest.raises(ActionMapError) as error:
        actions.load(keys)
    assert str(error.value) == (
        f"{keys}: unknown action 'lefft'; did you mean 'left'? (the game declares 'fire', "
        "'left', 'right'; an action file only rebinds those)")
    assert actions.bindings("fire") == ("space", "mouse_left") and "lefft" not in actions.names
    keys.write_text('[actions]\nfire = "f"\n')
    actions.load(keys)
    assert actions.bindings("fire") == ("f",)


def test_the_action_file_option_refuses_an_undeclared_action(tmp_path):
    from sinewy.core.app import App
    from sinewy.input.plugin import InputPlugin

    keys = tmp_path / "keys.json"
    keys.write_text('{"actions": {"jupm": "space"}}')
    plugin = InputPlugin(actions={"jump": ["j"]})
    plugin.actions_file = keys
    app = App([plugin], headless=True)
    with pytest.raises(ActionMapError, match=r"keys\.json: unknown action 'jupm'; did you mean "
                                             r"'jump'\? \(the game declares 'jump', 'quit';"):
        app.run(frames=1)


@pytest.mark.parametrize(("name", "text", "message"), [
    ("deep.json", '{"actions": {"fire": ' + "[" * 100_000 + "]" * 100_000 + "}}",
     r"deep\.json:1: not valid JSON: nested too deeply$"),
    ("deep.toml", "[actions]\nfire = 'a'\n\njump = " + "[" * 100_000 + "]" * 100_000 + "\n",
     r"deep\.toml:4: not valid TOML: nested too deeply$"),
    ("long.json", '{"actions":\n {"fire": "a",\n  "x": ' + "9" * 5000 + "}}",
     r"long\.json:3: not valid JSON: holds an integer too long to read$"),
    ("long.toml", "[actions]\nfire = 'a'\nx = " + "9" * 5000 + "\n",
     r"long\.toml:3: not valid TOML: holds an integer too long to read$"),
    ("key.toml", '[actions]\n"' + "k" * 100_000 + '" = 3\n',
     r"key\.toml: action 'k+\.\.\.k+': expected a key name or a list of key names, got 3$"),
    ("value.json", '{"actions": {"fire": ["' + "v" * 100_000 + '"]}}',
     r"value\.json: action 'fire': unknown key or button 'v+\.\.\.v+' \(keys"),
    ("top.json", '{"actions": {}, "' + "t" * 100_000 + '": 1}',
     r"top\.json: unknown top-level keys \['t+\.\.\.t+'\] \(the tables read are "
     r"'actions', 'axes' and 'gamepad'\)$"),
    ("big.toml", "[actions]\n" + "# padding\n" * 30_000, r"big\.toml: larger than 262144 bytes"),
    ("utf.toml", "[actions]\nfire = 'a'\n# \udcff\n", r"utf\.toml:3: not UTF-8 text$"),
])
def test_hostile_action_maps_name_the_file_and_line_briefly(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    with pytest.raises(ActionMapError) as error:
        load_action_map(path)
    assert re.search(message, str(error.value)), str(error.value)[:300]
    assert len(str(error.value)) < 400 + len(str(path))


def test_a_file_starting_with_a_utf8_bom_loads(tmp_path):
    """Windows editors write a byte order mark first; TOML and JSON both mean the same without
    it."""
    (tmp_path / "keys.toml").write_bytes(b'\xef\xbb\xbf[actions]\nfire = ["enter"]\n')
    (tmp_path / "keys.json").write_bytes(b'\xef\xbb\xbf{"actions": {"fire": ["enter"]}}')
    for name in ("keys.toml", "keys.json"):
        assert load_action_map(tmp_path / name).actions == {"fire": ("enter",)}
    (tmp_path / "twice.toml").write_bytes(b'\xef\xbb\xbf\xef\xbb\xbf[actions]\n')
    with pytest.raises(ActionMapError, match=r"twice\.toml: not valid TOML"):
        load_action_map(tmp_path / "twice.toml")
