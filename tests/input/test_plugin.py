"""The plugin in an App: a scripted game recorded and replayed frame for frame, the run options."""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass

import pytest
from sinewy.core.app import App, Stage
from sinewy.core.plugin import PluginLoadError
from sinewy.input.actions import Actions
from sinewy.input.events import CursorMove, Press, Release, Scroll
from sinewy.input.plugin import InputPlugin
from sinewy.input.recording import read_input_file
from sinewy.input.sources import ScriptedSource
from sinewy.input.state import InputState

SPEED = 3.0
BINDINGS = {"left": ["a", "left"], "right": ["d", "right"], "jump": ["space", "mouse_left"]}
SCRIPT = [
    (2, Press("d")),
    (5, Press("space")),
    (5, Release("space")),
    (9, Press("left")),
    (12, Release("d")),
    (14, CursorMove(40.5, 12.25)),
    (14, Scroll(0.0, -1.0)),
    (17, Press("mouse_left")),
    (18, Release("left")),
    (21, Release("mouse_left")),
    (23, Press("a")),
    (29, Release("a")),
]
FRAMES = 32


@dataclass
class Player:
    x: float = 0.0
    jumps: int = 0


def game(plugin: InputPlugin, **app_options) -> tuple[App, list[tuple]]:
    """A small game: UPDATE moves the player by the left/right axis and counts jump presses."""
    app = App([plugin], **app_options)
    player = Player()
    trace: list[tuple] = []

    def move(app: App) -> None:
        actions = app.resource(Actions)
        player.x += actions.axis("left", "right") * SPEED * app.time.fixed_dt
        player.jumps += actions.pressed("jump")

    def observe(app: App) -> None:
        state = app.resource(InputState)
        trace.append((app.time.frame, app.time.step, player.x, player.jumps, state.snapshot()))

    app.add_system(move, Stage.UPDATE)
    app.add_system(observe, Stage.RENDER)
    return app, trace


def test_scripted_game_recorded_then_replayed_is_identical_each_frame(tmp_path):
    path = tmp_path / "session.jsonl"
    app, recorded = game(
        InputPlugin(ScriptedSource(SCRIPT), actions=BINDINGS, record=path), headless=True
    )
    app.run(frames=FRAMES)
    assert len(recorded) == FRAMES
    xs = [row[2] for row in recorded]
    step = SPEED / 60
    # d from frame 2, cancelled by left over 9..11; left alone over 12..17; a over 23..28
    assert xs[2] == pytest.approx(step) and max(xs) == pytest.approx(7 * step)
    assert xs[17] == pytest.approx(step) and xs[-1] == pytest.approx(-5 * step)
    assert recorded[-1][3] == 2  # the tap at frame 5 and mouse_left at 17

    log = read_input_file(path)
    assert log.frames == FRAMES and log.fixed_dt == 1 / 60
    assert log.events == SCRIPT and log.frame_dts == [(0, 1 / 60)]

    replay_app, replayed = game(InputPlugin(replay=path, actions=BINDINGS), headless=True)
    replay_app.run()  # the replay stops the App after the recorded frames
    assert replayed == recorded


def test_variable_frame_times_are_replayed_exactly(tmp_path):
    """A windowed session (real clock: 0..n steps a frame) replays on a headless App."""

    class JitterClock:
        def __init__(self) -> None:
            self.dts = [0.004, 0.031, 0.017, 0.0, 0.052, 0.013] * 6

        def start(self) -> None:
            pass

        def tick(self) -> float:
            return self.dts.pop(0)

    path = tmp_path / "windowed.jsonl"
    app, recorded = game(
        InputPlugin(ScriptedSource(SCRIPT), actions=BINDINGS, record=path), clock=JitterClock()
    )
    app.run(frames=FRAMES)
    steps = [row[1] for row in recorded]
    assert len(set(b - a for a, b in zip([0, *steps], steps, strict=False))) > 2
    assert len(read_input_file(path).frame_dts) > 1

    replay_app, replayed = game(InputPlugin(replay=path, actions=BINDINGS), headless=True)
    replay_app.run()
    assert replayed == recorded


def test_hand_written_script_file_drives_actions(tmp_path):
    script = tmp_path / "script.jsonl"
    lines = [
        {"format": "sinewy-input", "version": 1},
        {"frame": 1, "press": "right"},
        {"frame": 4, "release": "right"},
    ]
    script.write_text("".join(json.dumps(line) + "\n" for line in lines))
    app, trace = game(InputPlugin(script=script, actions=BINDINGS), headless=True)
    app.run(frames=6)
    assert [row[2] for row in trace] == pytest.approx([n * SPEED / 60 for n in (0, 1, 2, 3, 3, 3)])


def test_live_window_resource_without_handle_gives_no_input():
    from sinewy.core.app import Window

    app, trace = game(InputPlugin(actions=BINDINGS), headless=True)
    app.insert_resource(Window(handle=None, width=64, height=64))
    app.run(frames=3)
    assert [row[4][0] for row in trace] == [0, 1, 2]
    assert all(row[2] == 0.0 for row in trace)


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="sinewy run")
    InputPlugin().sinewy_run_options(parser)
    return parser.parse_args(argv)


def test_run_options_record_and_replay(tmp_path):
    record = tmp_path / "cli.jsonl"
    actions = tmp_path / "keys.toml"
    actions.write_text('[actions]\nleft = "a"\nright = "d"\njump = "space"\n')
    script = tmp_path / "script.jsonl"
    script.write_text('{"format":"sinewy-input","version":1}\n{"frame":0,"press":"d"}\n')

    plugin = InputPlugin(actions={"left": [], "right": [], "jump": []})  # declared, unbound
    options = parse(
        ["--input-script", str(script), "--record-input", str(record),
         "--input-actions", str(actions)]
    )
    app, recorded = game(plugin, headless=True)
    plugin.sinewy_configure(app, options)
    app.run(frames=5)
    assert recorded[-1][2] == pytest.approx(5 * SPEED / 60)
    assert read_input_file(record).frames == 5

    plugin = InputPlugin(actions={"left": [], "right": [], "jump": []})
    app, replayed = game(plugin, headless=True)
    plugin.sinewy_configure(app, parse(["--replay-input", str(record),
                                        "--input-actions", str(actions)]))
    app.run()
    assert replayed == recorded


def test_script_and_replay_options_exclude_each_other(capsys):
    with pytest.raises(SystemExit):
        parse(["--input-script", "a.jsonl", "--replay-input", "b.jsonl"])
    assert "not allowed with argument" in capsys.readouterr().err


def test_replay_with_another_fixed_dt_is_a_clear_error(tmp_path):
    path = tmp_path / "session.jsonl"
    app, _ = game(InputPlugin(ScriptedSource(SCRIPT), actions=BINDINGS, record=path), headless=True)
    app.run(frames=3)
    app, _ = game(InputPlugin(replay=path, actions=BINDINGS), headless=True, fixed_dt=1 / 30)
    message = r"session\.jsonl: recorded with fixed_dt .* --fixed-dt"
    with pytest.raises(PluginLoadError, match=message):
        app.run(frames=1)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"record": "/nonexistent-dir/x.jsonl"}, r"x\.jsonl: cannot record input there"),
        ({"actions": {"jump": ["spcae"]}}, r"action 'jump': unknown key or button 'spcae'"),
        ({"replay": "/nonexistent.jsonl"}, r"nonexistent\.jsonl: cannot read input file"),
        ({"script": "a.jsonl", "replay": "b.jsonl"}, r"give one of source, script, replay"),
    ],
)
def test_bad_plugin_options_fail_the_build_clearly(options, message):
    app = App([InputPlugin(**options)], headless=True)
    with pytest.raises(PluginLoadError, match=message):
        app.run(frames=1)


def test_rebinding_at_run_time_takes_effect_next_frame():
    source = ScriptedSource([(0, Press("w")), (3, Release("w")), (3, Press("d"))])
    app, trace = game(InputPlugin(source, actions=BINDINGS), headless=True)

    def rebind(app: App) -> None:
        if app.time.frame == 1:
            app.resource(Actions).rebind("right", "w")

    app.add_system(rebind, Stage.INPUT)
    app.run(frames=5)
    assert [row[2] for row in trace] == pytest.approx([n * SPEED / 60 for n in (0, 1, 2, 2, 2)])


def test_replay_can_keep_running_past_the_recording(tmp_path):
    path = tmp_path / "short.jsonl"
    app, _ = game(InputPlugin(ScriptedSource(SCRIPT), actions=BINDINGS, record=path), headless=True)
    app.run(frames=4)
    plugin = InputPlugin(replay=path, actions=BINDINGS, exit_after_replay=False)
    app, trace = game(plugin, headless=True)
    app.run(frames=9)
    assert len(trace) == 9


def test_recording_is_kept_when_an_earlier_shutdown_system_fails(tmp_path):
    path = tmp_path / "crash.jsonl"
    app, _ = game(InputPlugin(ScriptedSource(SCRIPT), actions=BINDINGS, record=path), headless=True)

    def broken(app: App) -> None:
        raise RuntimeError("game failed at shutdown")

    app.add_system(broken, Stage.SHUTDOWN)  # added before the plugin's: runs first
    with pytest.raises(RuntimeError, match="game failed at shutdown"):
        app.run(frames=7)
    log = read_input_file(path)
    assert log.frames == 7 and log.events == [e for e in SCRIPT if e[0] < 7]


def test_recording_a_replay_gives_the_same_file(tmp_path):
    first, second = tmp_path / "first.jsonl", tmp_path / "second.jsonl"
    app, _ = game(InputPlugin(ScriptedSource(SCRIPT), actions=BINDINGS, record=first))
    app.run(frames=FRAMES)  # real clock: frame times vary
    app, _ = game(InputPlugin(replay=first, actions=BINDINGS, record=second), headless=True)
    app.run()
    assert second.read_bytes() == first.read_bytes()


def test_step_pressed_counts_each_press_once_on_a_real_clock():
    """Frames of 0, 1 and 2 fixed steps: ``pressed`` read in UPDATE double-counts or misses,
    ``step_pressed`` sees every press exactly once."""

    class JitterClock:
        def __init__(self) -> None:
            self.dts = [0.0, 0.034, 0.0, 0.017, 0.034, 0.0, 0.017] * 3

        def start(self) -> None:
            pass

        def tick(self) -> float:
            return self.dts.pop(0) if self.dts else 1 / 60

    # frames with steps: 1:2 3:1 4:2 6:1 8:2 10:1 11:2 13:1 15:2 17:1 18:2 20:1, others none;
    # a press in a frame without steps waits for the next step (one tap per such window here)
    taps = [1, 2, 4, 5, 9, 11, 14]
    script = [(f, e) for f in taps for e in (Press("space"), Release("space"))]
    script += [(16, Press("mouse_left")), (19, Release("mouse_left"))]
    counts = {"pressed": 0, "step_pressed": 0, "step_released": 0}

    def count(app: App) -> None:
        actions = app.resource(Actions)
        counts["pressed"] += actions.pressed("jump")
        counts["step_pressed"] += actions.step_pressed("jump")
        counts["step_released"] += actions.step_released("jump")

    app = App([InputPlugin(ScriptedSource(script), actions=BINDINGS)], clock=JitterClock())
    app.add_system(count, Stage.UPDATE)
    app.run(frames=21)
    assert counts["step_pressed"] == counts["step_released"] == 8  # 7 taps and one hold
    assert counts["pressed"] == 6  # taps at 1, 4, 11 seen twice; at 2, 5, 9, 14, 16 never


def test_action_file_option_overrides_the_plugins_bindings(tmp_path):
    keys = tmp_path / "keys.json"
    keys.write_text('{"actions": {"right": ["l"]}}')
    plugin = InputPlugin(ScriptedSource([(0, Press("d")), (1, Press("l"))]), actions=BINDINGS)
    app, trace = game(plugin, headless=True)
    plugin.sinewy_configure(app, parse(["--input-actions", str(keys)]))
    app.run(frames=2)
    actions = app.resource(Actions)
    assert actions.bindings("right") == ("l",) and actions.bindings("left") == ("a", "left")
    assert [row[2] for row in trace] == pytest.approx([0.0, SPEED / 60])  # d no longer moves


def test_plugin_actions_are_bound_before_startup_systems():
    app = App([InputPlugin(actions=BINDINGS)], headless=True)
    seen = []
    app.add_system(lambda app: seen.append(app.resource(Actions).bindings("jump")), Stage.STARTUP)
    app.run(frames=1)
    assert seen == [("space", "mouse_left")]


@pytest.mark.parametrize(("plugin_options", "game_binds", "stops_at"), [
    ({}, None, 6),  # escape, pressed in frame 5: the run ends with that frame
    ({}, ("q",), 9),  # the game bound quit to q: escape does nothing, q (frame 8) quits
    ({"quit_on": None}, None, 20),  # turned off: the run goes on
])
def test_quit_action_ends_the_run(plugin_options, game_binds, stops_at) -> None:
    script = [(5, Press("escape")), (6, Release("escape")), (8, Press("q"))]
    bindings = {} if game_binds is None else {"quit": game_binds}
    app = App([InputPlugin(ScriptedSource(script), actions=bindings, **plugin_options)],
              headless=True)
    app.run(frames=20)
    assert app.time.frame == stops_at
