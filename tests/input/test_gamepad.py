"""Gamepads with a scripted source (no pad is attached here): dead zones against plain numpy,
axis buttons, hot-plugging, several pads, a record/replay round trip, and bad action files and
input lines. The glfw path is driven by fakes of glfw's gamepad functions."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import glfw
import numpy as np
import pytest
from sinewy.core.app import App, Stage
from sinewy.input.actions import ActionMap, ActionMapError, Actions, load_action_map
from sinewy.input.events import PadAxes, PadConnect, PadDisconnect, Press, Release
from sinewy.input.gamepad import GamepadSettings
from sinewy.input.keys import UnknownControlError
from sinewy.input.plugin import InputPlugin
from sinewy.input.recording import InputFileError, read_input_file
from sinewy.input.sources import Gamepads, ScriptedSource
from sinewy.input.state import InputState


def radial(x: np.ndarray, y: np.ndarray, zone: float) -> tuple[np.ndarray, np.ndarray]:
    """The radial dead zone written out with numpy: 0 inside, length rescaled to 0..1 beyond."""
    length = np.hypot(x, y)
    out = np.clip((length - zone) / (1 - zone), 0, 1)
    scale = np.divide(out, length, out=np.zeros_like(length), where=length > zone)
    return x * scale, y * scale


def linear(raw: np.ndarray, zone: float) -> np.ndarray:
    """A trigger: -1..1 to 0..1, then 0 up to the dead zone and rescaled from there."""
    return np.clip(((raw + 1) / 2 - zone) / (1 - zone), 0, 1)


def frame(state: InputState, *events) -> InputState:
    state.begin_frame()
    for event in events:
        state.apply(event)
    return state


@pytest.mark.parametrize("zone", [0.15, 0.0, 0.3])
def test_dead_zones_match_plain_numpy(zone):
    rng = np.random.default_rng(7)
    raw = rng.uniform(-1, 1, size=(400, 6))
    raw[:40, :4] *= 0.2  # plenty inside the dead zone
    state = InputState()
    actions = Actions(state)
    actions.bind_axis("move", "pad_left_x", "pad_left_y")
    actions.bind_axis("look", "pad_right_x", "pad_right_y")
    actions.bind_axis("throttle", "pad_right_trigger")
    state.configure_gamepad(GamepadSettings(dead_zone=zone))
    lx, ly = radial(raw[:, 0], raw[:, 1], zone)
    rx, ry = radial(raw[:, 2], raw[:, 3], zone)
    rt = linear(raw[:, 5], zone)
    got = []
    for row in raw:
        frame(state, PadAxes(0, tuple(float(v) for v in row)))
        got.append((*actions.vector("move"), *actions.vector("look"), actions.value("throttle"),
                    state.axis("pad0_left_trigger")))
    got = np.array(got)
    np.testing.assert_allclose(got[:, 0], lx, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], ly, atol=1e-12)
    np.testing.assert_allclose(got[:, 2], rx, atol=1e-12)
    np.testing.assert_allclose(got[:, 3], ry, atol=1e-12)
    np.testing.assert_allclose(got[:, 4], rt, atol=1e-12)
    np.testing.assert_allclose(got[:, 5], linear(raw[:, 4], zone), atol=1e-12)
    inside = np.hypot(raw[:, 0], raw[:, 1]) <= zone
    assert inside.sum() > (10 if zone else -1) and (got[inside, :2] == 0).all()
    assert np.hypot(got[:, 0], got[:, 1]).max() <= 1.0 + 1e-12


def test_output_starts_at_zero_past_the_dead_zone_and_keeps_the_direction():
    state = InputState()
    for length, expected in [(0.15, 0.0), (0.16, 0.01 / 0.85), (0.575, 0.5), (1.0, 1.0)]:
        direction = np.array([0.6, -0.8])
        x, y = direction * length
        frame(state, PadAxes(0, (x, y, 0.0, 0.0, -1.0, -1.0)))
        got = np.array([state.axis("pad_left_x"), state.axis("pad_left_y")])
        assert np.hypot(*got) == pytest.approx(expected, abs=1e-12)
        if expected:
            np.testing.assert_allclose(got / np.hypot(*got), direction, atol=1e-12)
    frame(state, PadAxes(0, (1.0, 1.0, 0.0, 0.0, -1.0, -1.0)))  # a square gate's corner
    assert np.hypot(state.axis("pad_left_x"), state.axis("pad_left_y")) == pytest.approx(1.0)


def test_axes_as_buttons_cross_the_trigger_threshold():
    state = InputState()
    actions = Actions(state, {"left": ["pad_left_x-", "pad_dpad_left"],
                              "fire": "pad_right_trigger"})
    state.configure_gamepad(GamepadSettings(trigger_threshold=0.5))
    # after the 0.15 dead zone, 0.5 is reached at a raw 0.575 (stick) / 0.15 (trigger, -1..1)
    frame(state, PadAxes(0, (-0.57, 0.0, 0.0, 0.0, -1.0, 0.14)))
    assert not actions.held("left") and not actions.held("fire")
    frame(state, PadAxes(0, (-0.58, 0.0, 0.0, 0.0, -1.0, 0.16)))
    assert actions.pressed("left") and actions.pressed("fire")
    assert state.pressed("pad0_left_x-") and state.held("pad_left_x-")
    frame(state, Press("pad0_dpad_left"))  # a second binding down: no new press
    assert actions.held("left") and not actions.pressed("left")
    frame(state, PadAxes(0, (0.0, 0.0, 0.0, 0.0, -1.0, -1.0)))
    assert actions.held("left") and actions.released("fire")
    frame(state, Release("pad0_dpad_left"))
    assert actions.released("left")
    frame(state, PadAxes(0, (0.9, 0.0, 0.0, 0.0, -1.0, -1.0)))
    assert state.pressed("pad_left_x+") and not state.held("pad_left_x-")


def test_hot_plugging_follows_the_earliest_connected_pad():
    state = InputState()
    actions = Actions(state, {"fire": "pad_a"})
    frame(state)
    assert state.active_pad is None and state.axis("pad_left_x") == 0.0
    frame(state, PadConnect(2, "Pad two"))
    assert state.active_pad == 2 and state.pads[2].name == "Pad two"
    frame(state, PadConnect(0, "Pad zero"), Press("pad0_a"))
    assert state.active_pad == 2  # the earlier one keeps the pad_ controls
    assert state.held("pad0_a") and not actions.held("fire")
    frame(state, Press("pad2_a"), PadAxes(2, (0.9, 0.0, 0.0, 0.0, -1.0, -1.0)))
    assert actions.pressed("fire") and state.axis("pad_left_x") > 0.8
    frame(state, PadDisconnect(2))  # pad 0 takes over, its a held: fire stays held
    assert state.active_pad == 0 and 2 not in state.pads
    assert actions.held("fire") and not actions.pressed("fire") and not actions.released("fire")
    assert state.released("pad2_a") and state.released("pad2_left_x+")
    assert state.axis("pad_left_x") == 0.0 and state.axis("pad2_left_x") == 0.0
    frame(state, PadDisconnect(0))
    assert actions.released("fire") and state.active_pad is None
    assert not any(c.startswith("pad") for c in state.held_controls)
    frame(state, PadDisconnect(0))  # a second disconnect changes nothing
    assert state.pads == {}


def test_a_chosen_pad_and_pads_named_by_index():
    state = InputState()
    actions = Actions(state, {"one": "pad_a", "two": "pad1_a"})
    actions.update(ActionMap(gamepad={"pad": 1}))
    frame(state, PadConnect(0), PadConnect(1), Press("pad0_a"))
    assert state.active_pad == 1 and not actions.held("one") and not actions.held("two")
    frame(state, Press("pad1_a"))
    assert actions.pressed("one") and actions.pressed("two")
    frame(state, PadDisconnect(1))
    assert state.active_pad is None and actions.released("one")  # pad 0 is not the chosen one
    frame(state, Press("pad_a"))  # a script's press with the chosen pad gone: the chosen pad's
    assert state.active_pad == 1 and actions.pressed("one") and actions.held("two")


def test_a_press_of_the_active_pad_and_a_pad_not_yet_connected():
    state = InputState()
    frame(state, Press("pad_b"))  # a hand-written script: pad 0 then
    assert list(state.pads) == [0] and state.held("pad0_b") and state.held("pad_b")
    frame(state, Press("pad3_x"))
    assert list(state.pads) == [0, 3] and not state.held("pad_x")
    frame(state, Release("pad_b"))
    assert not state.held("pad0_b") and state.released("pad_b")


KEYS = """\
[actions]
fire = ["space", "pad_a", "pad_right_trigger"]
left = ["left", "pad_dpad_left", "pad_left_x-"]

[axes]
move = ["pad_left_x", "pad_left_y"]
zoom = "pad_left_trigger"

[gamepad]
dead_zone = 0.2
trigger_threshold = 0.4
"""


def test_an_action_file_binds_buttons_axes_and_settings(tmp_path):
    path = tmp_path / "keys.toml"
    path.write_text(KEYS)
    parsed = load_action_map(path)
    assert parsed.axes == {"move": ("pad_left_x", "pad_left_y"), "zoom": ("pad_left_trigger",)}
    assert parsed.gamepad == {"dead_zone": 0.2, "trigger_threshold": 0.4}
    state = InputState()
    actions = Actions(state, {"fire": "space", "left": "left"})
    actions.bind_axis("move", "pad_right_x", "pad_right_y")
    actions.bind_axis("zoom", "pad_right_trigger")
    actions.load(path)
    assert actions.bindings("fire") == ("space", "pad_a", "pad_right_trigger")
    assert actions.axis_bindings("move") == ("pad_left_x", "pad_left_y")
    assert state.gamepad == GamepadSettings(dead_zone=0.2, trigger_threshold=0.4)
    frame(state, PadAxes(0, (0.3, -0.4, 0.0, 0.0, 0.0, -1.0)))
    x, y = radial(np.array(0.3), np.array(-0.4), 0.2)
    assert actions.vector("move") == pytest.approx((float(x), float(y)), abs=1e-12)
    assert actions.value("zoom") == pytest.approx(float(linear(np.array(0.0), 0.2)))
    with pytest.raises(ActionMapError, match=r"keys\.toml: unknown axis action 'aim'"):
        actions.rebind_declared(ActionMap(axes={"aim": ("pad_left_x",)}), str(path))
    with pytest.raises(LookupError, match="two-axis action: read it with vector"):
        actions.value("move")


@pytest.mark.parametrize(("text", "message"), [
    ("[gamepad]\ndead_zone = 1.5\n",
     r"keys\.toml: \[gamepad\] dead_zone: expected a number from 0 to below 1, got 1\.5$"),
    ("[gamepad]\ndeadzone = 0.1\n",
     r"keys\.toml: \[gamepad\] unknown setting 'deadzone'; did you mean 'dead_zone'\?"),
    ("[gamepad]\npad = 16\n",
     r"keys\.toml: \[gamepad\] pad: expected a joystick index from 0 to 15, got 16$"),
    ("[gamepad]\ntrigger_threshold = 'high'\n",
     r"keys\.toml: \[gamepad\] trigger_threshold: expected a number above 0 and at most 1"),
    ("gamepad = 3\n", r"keys\.toml: \[gamepad\] expected a table of settings, got int$"),
    ("[axes]\nmove = ['pad_left_z', 'pad_left_y']\n",
     r"keys\.toml: \[axes\] 'move': unknown gamepad axis 'pad_left_z'; did you mean "
     r"'pad_left_y' or 'pad_left_x'"),
    ("[axes]\nmove = ['pad_a']\n", r"keys\.toml: \[axes\] 'move': unknown gamepad axis 'pad_a'"),
    ("[axes]\nmove = ['pad_left_x', 'pad_left_y', 'pad_right_x']\n",
     r"keys\.toml: \[axes\] 'move': expected a gamepad axis or a list of two \(x, y\)"),
    ("[axes]\nmove = 2\n", r"keys\.toml: \[axes\] 'move': expected a gamepad axis"),
    ("[actions]\nleft = 'pad_left_x'\n",
     r"keys\.toml: action 'left': 'pad_left_x' is a stick axis: .*'pad_left_x\+' or "
     r"'pad_left_x-'$"),
    ("[actions]\nfire = 'pad_aa'\n",
     r"keys\.toml: action 'fire': unknown key or button 'pad_aa'; did you mean 'pad_a'"),
    ("[actions]\nfire = 'pad16_a'\n", r"keys\.toml: action 'fire': unknown key or button"),
])
def test_bad_gamepad_entries_give_one_line_naming_file_and_field(tmp_path, text, message):
    path = tmp_path / "keys.toml"
    path.write_text(text)
    with pytest.raises(ActionMapError) as error:
        load_action_map(path)
    assert re.search(message, str(error.value)), str(error.value)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize(("line", "message"), [
    ('{"frame": 0, "pad": 16, "connect": "x"}', r":2: field 'pad' must be a joystick index"),
    ('{"frame": 0, "pad": true, "connect": "x"}', r":2: field 'pad' must be a joystick index"),
    ('{"frame": 0, "pad": 0, "axes": [0, 0, 0]}', r":2: field 'axes' must be 6 numbers"),
    ('{"frame": 0, "pad": 0, "axes": [0, 0, 0, 0, 0, 1.5]}', r":2: field 'axes' must be 6"),
    ('{"frame": 0, "pad": 0, "disconnect": 1}', r":2: field 'disconnect' must be true"),
    ('{"frame": 0, "pad": 0, "connect": "x", "axes": []}', r":2: a pad event has 'frame', 'pad'"),
    ('{"frame": 0, "press": "pad0_left_x+"}', r":2: field 'press': 'pad0_left_x\+' follows its"),
])
def test_bad_pad_lines_name_the_file_line_and_field(tmp_path, line, message):
    path = tmp_path / "bad.jsonl"
    path.write_text('{"format": "sinewy-input", "version": 2}\n' + line + "\n")
    with pytest.raises(InputFileError, match=r"bad\.jsonl" + message):
        read_input_file(path)


SCRIPT = [
    (1, PadConnect(0, "Fake pad")),
    (2, PadAxes(0, (0.1, 0.05, 0.0, 0.0, -1.0, -1.0))),  # inside the dead zone
    (3, PadAxes(0, (0.7071067690849304, -0.7071067690849304, 0.25, 0.0, -1.0, 0.3))),
    (4, Press("pad0_a")),
    (6, Release("pad0_a")),
    (6, PadAxes(0, (-1.0, 0.0, 0.0, 0.0, 0.5, -1.0))),
    (8, PadConnect(1, "Second")),
    (8, Press("pad1_start")),
    (9, PadDisconnect(0)),
    (11, PadAxes(1, (0.0, 0.9, 0.0, 0.0, -1.0, -1.0))),
    (13, PadDisconnect(1)),
]
FRAMES = 15


def pad_game(plugin: InputPlugin) -> tuple[App, list[tuple]]:
    app = App([plugin], headless=True)
    trace: list[tuple] = []

    def declare(app: App) -> None:
        actions = app.resource(Actions)
        actions.bind("fire", "space", "pad_a")
        actions.bind("right", "pad_left_x+")
        actions.bind_axis("move", "pad_left_x", "pad_left_y")

    def observe(app: App) -> None:
        actions = app.resource(Actions)
        state = app.resource(InputState)
        trace.append((state.snapshot(), actions.vector("move"), actions.held("fire"),
                      actions.pressed("fire"), actions.held("right"), state.active_pad))

    app.add_system(declare, Stage.STARTUP)
    app.add_system(observe, Stage.RENDER)
    return app, trace


def test_a_recorded_pad_session_replays_exactly(tmp_path):
    recording = tmp_path / "pads.jsonl"
    app, played = pad_game(InputPlugin(ScriptedSource(SCRIPT), record=recording))
    app.run(frames=FRAMES)
    assert [row[5] for row in played] == [None, *[0] * 8, 1, 1, 1, 1, None, None]
    assert played[3][1] == pytest.approx(radial(np.array(0.7071067690849304),
                                                 np.array(-0.7071067690849304), 0.15))
    assert played[2][1] == (0.0, 0.0) and played[4][3] and played[11][1][1] > 0.8
    lines = [json.loads(line) for line in recording.read_text().splitlines()]
    assert lines[0]["version"] == 2 and lines[0]["frames"] == FRAMES
    assert {"frame": 3, "pad": 0, "axes": [0.7071067690849304, -0.7071067690849304, 0.25, 0.0,
                                           -1.0, 0.3]} in lines
    assert {"frame": 9, "pad": 0, "disconnect": True} in lines
    assert read_input_file(recording).events == SCRIPT
    app, replayed = pad_game(InputPlugin(replay=recording))
    app.run()
    assert replayed == played


class FakePads:
    """glfw's gamepad functions over pads the test plugs in and moves."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.pads: dict[int, tuple[list[int], list[float]]] = {}
        self.callback = None
        self.reads: list[int] = []
        monkeypatch.setattr(glfw, "set_joystick_callback", self._set_callback)
        monkeypatch.setattr(glfw, "joystick_present", lambda jid: jid in self.pads)
        monkeypatch.setattr(glfw, "joystick_is_gamepad", lambda jid: jid in self.pads and jid != 5)
        monkeypatch.setattr(glfw, "get_gamepad_name", lambda jid: f"Fake {jid}")
        monkeypatch.setattr(glfw, "get_gamepad_state", self._state)

    def _set_callback(self, callback):
        self.callback = callback

    def _state(self, jid: int):
        self.reads.append(jid)
        if jid not in self.pads:
            return None
        buttons, axes = self.pads[jid]
        return SimpleNamespace(buttons=list(buttons), axes=list(axes))

    def plug(self, jid: int, notify: bool = True) -> None:
        self.pads[jid] = ([0] * 15, [0.0, 0.0, 0.0, 0.0, -1.0, -1.0])
        if notify:
            self.callback(jid, glfw.CONNECTED)

    def unplug(self, jid: int) -> None:
        self.pads.pop(jid, None)
        self.callback(jid, glfw.DISCONNECTED)


def test_the_glfw_path_reads_pads_once_a_poll_and_hot_plugs(monkeypatch):
    fake = FakePads(monkeypatch)
    fake.plug(1, notify=False)  # there before the source
    fake.plug(5, notify=False)  # a joystick with no gamepad mapping: not a pad
    pads = Gamepads()
    assert pads.poll() == [PadConnect(1, "Fake 1")]
    assert pads.poll() == [] and fake.reads == [1, 1]
    fake.pads[1][0][0] = 1  # a
    fake.pads[1][0][14] = 1  # dpad_left
    fake.pads[1][1][0] = 0.5
    fake.pads[1][1][5] = 1.25  # out of range: clamped
    assert pads.poll() == [Press("pad1_a"), Press("pad1_dpad_left"),
                           PadAxes(1, (0.5, 0.0, 0.0, 0.0, -1.0, 1.0))]
    fake.pads[1][0][0] = 0
    fake.plug(0)
    assert pads.poll() == [PadConnect(0, "Fake 0"), Release("pad1_a")]
    fake.unplug(1)
    fake.plug(1)
    assert pads.poll() == [PadDisconnect(1), PadConnect(1, "Fake 1")]
    fake.unplug(0)
    fake.unplug(3)  # never connected: nothing
    assert pads.poll() == [PadDisconnect(0)]
    pads.close()
    assert fake.callback is not None and fake.callback != pads._on_joystick


def test_the_window_source_delivers_pad_events(glfw_window, monkeypatch):
    fake = FakePads(monkeypatch)
    from sinewy.input.sources import GlfwSource
    source = GlfwSource(glfw_window)
    state = InputState()
    frame(state, *source.poll(0))
    fake.plug(0)
    fake.pads[0][0][1] = 1
    frame(state, *source.poll(1))
    assert state.active_pad == 0 and state.pressed("pad_b")
    source.close()
    assert fake.callback is not None and fake.callback != source.gamepads._on_joystick


def test_pad_events_need_known_controls():
    with pytest.raises(UnknownControlError, match="follows its pad's axes"):
        Press("pad_right_trigger")


def test_the_example_of_docs_input_md_runs(tmp_path, monkeypatch):
    """docs/input.md's gamepad example as written: its keys.toml, then its pad.py."""
    page = (Path(__file__).resolve().parents[2] / "docs" / "input.md").read_text()
    section = page[page.index("## Gamepads"):page.index("## Sources")]
    blocks = dict(re.findall(r'```\w+ title="([^"]+)"\n(.*?)```', section, flags=re.S))
    assert sorted(blocks) == ["keys.toml", "pad.py"]
    for name, text in blocks.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks["pad.py"], str(tmp_path / "pad.py"), "exec"), {"__name__": "pad"})
    errors = re.findall(r"^(keys\.toml: .*)$", section, flags=re.M)
    assert len(errors) == 3
    for line, entry in zip(errors, ["[gamepad]\ndead_zone = 1.5\n",
                                    "[axes]\nmove = ['pad_left_z', 'pad_left_y']\n",
                                    "[actions]\nleft = 'pad_left_x'\n"], strict=True):
        (tmp_path / "keys.toml").write_text(entry)
        with pytest.raises(ActionMapError) as error:
            load_action_map("keys.toml")
        assert str(error.value).startswith(line.removesuffix("..."))
