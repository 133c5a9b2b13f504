"""sinewy.core.app.App: stages, the fixed-timestep loop, resources, events, worlds, tables."""

from __future__ import annotations

import gc
import time
from dataclasses import dataclass

import esper
import numpy as np
import pytest
from sinewy.core.app import App, MissingResourceError, Order, Stage, Time, Window
from sinewy.core.clock import FixedClock, RealClock
from sinewy.core.plugin import MissingPluginError, Plugin, PluginLoadError, hookimpl


class ScriptedClock:
    """Frame times from a list (then zeros)."""

    def __init__(self, dts: list[float]) -> None:
        self.dts = list(dts)
        self.started = False

    def start(self) -> None:
        self.started = True

    def tick(self) -> float:
        return self.dts.pop(0) if self.dts else 0.0


@dataclass
class Position:
    x: float = 0.0


@dataclass
class Ping:
    n: int


def recorder(log: list[str], label: str):
    def system(app: App) -> None:
        log.append(f"{label}{app.time.frame}")

    return system


class Hooks(Plugin):
    def __init__(self, log: list[str]) -> None:
        self.log = log

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        self.log.append("build")

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        self.log.append("startup-hook")

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        self.log.append("shutdown-hook")


def test_stage_order_within_and_around_frames() -> None:
    log: list[str] = []
    app = App([Hooks(log)], headless=True)
    for stage in reversed(Stage):  # insertion order must not matter across stages
        app.add_system(recorder(log, stage.name[0] + stage.name[1]), stage)
    app.add_system(recorder(log, "U2-"), Stage.UPDATE)
    app.run(frames=2)
    frame = ["IN{}", "UP{}", "U2-{}", "CO{}", "AN{}", "RE{}"]
    assert log == [
        "build", "startup-hook", "ST0",
        *[s.format(0) for s in frame], *[s.format(1) for s in frame],
        "SH2", "shutdown-hook",
    ]


def test_order_within_a_stage_and_systems_added_while_running() -> None:
    log: list[str] = []
    app = App(headless=True)
    app.add_system(recorder(log, "last"), Stage.RENDER, order=Order.LAST)
    app.add_system(recorder(log, "a"), Stage.RENDER)
    app.add_system(recorder(log, "first"), Stage.RENDER, order=Order.FIRST)
    app.add_system(recorder(log, "early"), Stage.RENDER, order=Order.EARLY)
    app.add_system(recorder(log, "b"), Stage.RENDER, order=Order.DEFAULT)
    app.add_system(recorder(log, "late"), Stage.RENDER, order=Order.LATE)
    app.add_system(recorder(log, "first-too"), Stage.RENDER, order=Order.FIRST)

    def add_more(app: App) -> None:
        if app.time.frame == 0:
            app.add_system(recorder(log, "new"), Stage.RENDER)

    app.add_system(add_more, Stage.RENDER, order=Order.LATE)
    app.run(frames=2)
    frame = ["first", "first-too", "early", "a", "b", "late", "last"]
    assert log == [f"{name}0" for name in frame] + [
        f"{name}1" for name in [*frame[:5], "new", *frame[5:]]
    ]
    with pytest.raises(TypeError, match=r"order must be one of Order.FIRST, .*Order.LAST; got 10"):
        app.add_system(recorder(log, "x"), Stage.RENDER, order=10)


def test_headless_runs_are_deterministic_one_step_per_frame() -> None:
    def run_once() -> tuple[Time, float]:
        app = App(headless=True, fixed_dt=1 / 50)
        body = app.spawn(Position())

        def move(app: App) -> None:
            esper.component_for_entity(body, Position).x += 3.0 * app.time.fixed_dt

        app.add_system(move)
        app.run(frames=100)
        with app.use_world():
            return app.time, esper.component_for_entity(body, Position).x

    (time_a, x_a), (time_b, x_b) = run_once(), run_once()
    assert (time_a.frame, time_a.step, time_a.elapsed) == (time_b.frame, time_b.step,
                                                           time_b.elapsed) and x_a == x_b
    assert time_a.frame == 100 and time_a.step == 100 and time_a.frame_steps == 1
    assert time_a.alpha == 0.0 and time_a.dt == 1 / 50
    assert time_a.elapsed == pytest.approx(2.0)
    assert x_a == pytest.approx(6.0)


def test_fixed_steps_accumulate_and_alpha_interpolates() -> None:
    clock = ScriptedClock([0.125, 0.125, 0.5, 0.375, 0.0])
    app = App(fixed_dt=0.25, clock=clock)
    seen: list[tuple[int, float]] = []
    app.add_system(lambda app: seen.append((app.time.frame_steps, app.time.alpha)), Stage.RENDER)
    app.run(frames=5)
    assert clock.started
    assert seen == [(0, 0.5), (1, 0.0), (2, 0.0), (1, 0.5), (0, 0.5)]
    assert app.time.step == 4 and app.time.elapsed == 1.125


def test_fps_is_the_real_rate_whatever_the_clock() -> None:
    """A headless App's clock says 60 frames a second; frames that take 25 ms of real time run
    at 40 a second, and fps says so (measured here with time.perf_counter, by the test)."""
    app = App(headless=True, fixed_dt=1 / 60)
    rates: list[float] = []

    def slow(app: App) -> None:
        end = time.perf_counter() + 0.025
        while time.perf_counter() < end:
            pass
        rates.append(app.time.fps)

    app.add_system(slow, Stage.RENDER)
    start = time.perf_counter()
    app.run(frames=60)
    real = 60 / (time.perf_counter() - start)
    assert rates[0] == 0.0 and rates[-1] > 0
    assert rates[-1] == pytest.approx(real, rel=0.25) and rates[-1] < 45


def test_max_steps_clamps_a_long_frame() -> None:
    app = App(fixed_dt=0.1, max_steps=3, clock=ScriptedClock([10.05, 0.1]))
    steps: list[int] = []
    app.add_system(lambda app: steps.append(app.time.frame), Stage.UPDATE)
    app.run(frames=2)
    assert steps == [0, 0, 0, 1]  # 3 steps in the long frame (backlog dropped), then 1
    assert 0.0 <= app.time.alpha < 1.0


def test_windowed_apps_use_the_real_clock() -> None:
    app = App()
    app.run(frames=3)
    assert isinstance(app.clock, RealClock)
    assert app.time.frame == 3 and app.time.elapsed > 0
    headless = App(headless=True, fixed_dt=0.5)
    headless.run(frames=1)
    assert isinstance(headless.clock, FixedClock) and headless.time.elapsed == 0.5


def test_exit_stops_after_the_current_frame_and_shuts_down() -> None:
    log: list[str] = []
    app = App([Hooks(log)], headless=True)

    def quit_at_4(app: App) -> None:
        log.append(f"U{app.time.frame}")
        if app.time.frame == 4:
            app.exit()

    app.add_system(quit_at_4)
    app.add_system(recorder(log, "R"), Stage.RENDER)
    app.run()
    frames = [entry for i in range(5) for entry in (f"U{i}", f"R{i}")]
    assert log == ["build", "startup-hook", *frames, "shutdown-hook"]
    assert app.time.frame == 5


def test_a_failing_system_still_shuts_down_cleanly() -> None:
    log: list[str] = []
    app = App([Hooks(log)], headless=True)

    def boom(app: App) -> None:
        if app.time.frame == 2:
            raise RuntimeError("boom")

    app.add_system(boom)
    app.add_system(recorder(log, "SH"), Stage.SHUTDOWN)
    with pytest.raises(RuntimeError, match="boom"):
        app.run(frames=10)
    assert log[-2:] == ["SH2", "shutdown-hook"]
    with pytest.raises(RuntimeError, match="shut down"):
        app.run(frames=1)


def test_frames_zero_runs_startup_and_shutdown_only() -> None:
    log: list[str] = []
    app = App(headless=True)
    for stage in Stage:
        app.add_system(recorder(log, stage.name), stage)
    app.run(frames=0)
    assert log == ["STARTUP0", "SHUTDOWN0"]
    with pytest.raises(ValueError, match="frames must be >= 0"):
        App().run(frames=-1)


def test_update_steps_one_frame_at_a_time() -> None:
    app = App(headless=True)
    app.add_system(lambda app: None)
    app.update()
    app.update()
    assert app.time.frame == 2 and app.time.step == 2
    app.shutdown()
    app.shutdown()  # once only


def test_resources_by_type() -> None:
    app = App()
    assert app.resource(Time) is app.time
    window = Window(handle=None, width=640, height=480)
    app.insert_resource(window)
    assert app.resource(Window) is window and app.has_resource(Window)
    app.insert_resource(Window(width=1))
    assert app.resource(Window).width == 1
    app.insert_resource(3, as_type=Position)
    assert app.resource(Position) == 3
    assert not app.has_resource(Ping)
    with pytest.raises(MissingResourceError, match=r"App has no Ping resource .*Time"):
        app.resource(Ping)


def test_events_live_for_the_frame_they_are_sent_and_the_next() -> None:
    app = App(headless=True)
    received: dict[str, list[tuple[int, list[int]]]] = {"early": [], "late": []}

    def sender(app: App) -> None:
        if app.time.frame in (1, 2):
            app.send(Ping(app.time.frame))
            app.send(Position(9))  # another type: not read as Ping

    def reader(label: str):
        def system(app: App) -> None:
            received[label].append((app.time.frame, [e.n for e in app.read(Ping)]))

        return system

    app.add_system(reader("early"), Stage.INPUT)  # runs before the sender each frame
    app.add_system(sender, Stage.UPDATE)
    app.add_system(reader("late"), Stage.RENDER)  # runs after it
    app.run(frames=5)
    # each system sees each event once: the late reader in the frame it was sent, the early one
    # in the next frame; from frame 4 on nothing is left
    assert received["late"] == [(0, []), (1, [1]), (2, [2]), (3, []), (4, [])]
    assert received["early"] == [(0, []), (1, []), (2, [1]), (3, [2]), (4, [])]


def test_events_outside_systems_read_everything_still_live() -> None:
    app = App(headless=True)
    app.send(Ping(0))  # before startup: readable in frame 0
    app.update()
    assert [e.n for e in app.read(Ping)] == [0]
    app.send(Ping(1))
    assert [e.n for e in app.read(Ping)] == [0, 1]
    app.update()
    assert [e.n for e in app.read(Ping)] == [1]
    app.update()
    assert app.read(Ping) == []


def test_each_app_owns_its_esper_world() -> None:
    a, b = App(headless=True), App(headless=True)
    assert a.world != b.world
    outside = esper.current_world
    ea = a.spawn(Position(1))
    eb = b.spawn(Position(2))
    assert esper.current_world == outside
    with a.use_world() as name:
        assert name == a.world and esper.current_world == a.world
        assert [p.x for _, p in esper.get_component(Position)] == [1]
        with b.use_world():
            assert [p.x for _, p in esper.get_component(Position)] == [2]
        assert esper.current_world == a.world
    assert esper.current_world == outside

    worlds: list[str] = []
    a.add_system(lambda app: worlds.append(esper.current_world))
    a.run(frames=1)
    assert worlds == [a.world] and ea == eb == 1


def test_tables_are_named_and_despawn_removes_rows() -> None:
    app = App(headless=True)
    columns = {"position": ((3,), np.float32)}
    bodies = app.table("bodies", columns, capacity=4)
    assert app.table("bodies") is bodies and app.table("bodies", columns) is bodies
    assert app.tables == {"bodies": bodies}
    with pytest.raises(ValueError, match="exists with columns"):
        app.table("bodies", {"position": ((2,), np.float32)})
    with pytest.raises(KeyError, match="no table 'ghosts'"):
        app.table("ghosts")
    entities = [app.spawn(Position()) for _ in range(3)]
    for e in entities:
        bodies.add(e, position=(e, e, e))
    app.despawn(entities[0])
    assert entities[0] not in bodies and len(bodies) == 2
    np.testing.assert_array_equal(bodies.position[:, 0], [entities[2], entities[1]])
    with app.use_world():
        assert not esper.entity_exists(entities[0])
    assert bodies.position.base is not None  # a view into the arena, not a private array
    assert app.arena.handle_of(bodies.position) >= 0


def test_systems_and_plugins_are_checked() -> None:
    app = App()
    with pytest.raises(TypeError, match=r"expected a Stage, OnEnter\(state\) or OnExit"):
        app.add_system(lambda app: None, "update")
    with pytest.raises(TypeError, match=r"expected a function f\(app\), got 42"):
        app.add_system(42)
    with pytest.raises(ValueError, match="fixed_dt must be > 0"):
        App(fixed_dt=0)
    with pytest.raises(ValueError, match="max_steps must be >= 1"):
        App(max_steps=0)
    assert app.systems(Stage.UPDATE) == []
    app.build()
    with pytest.raises(RuntimeError, match="before the App is built"):
        app.add_plugin(Hooks([]))


def test_a_collected_app_gives_its_world_back() -> None:
    app = App(headless=True)
    app.spawn(Position())
    name = app.world
    assert name in esper.list_worlds()
    del app
    gc.collect()
    assert name not in esper.list_worlds()


class Tracked(Plugin):
    """Logs its startup and shutdown; its startup raises when ``fail`` is set."""

    def __init__(self, log: list[str], fail: bool = False) -> None:
        self.log = log
        self.fail = fail

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        if self.fail:
            raise RuntimeError("no device")
        self.log.append(f"{self.name} up")

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        self.log.append(f"{self.name} down")


class First(Tracked):
    pass


class Second(Tracked):
    requires = ("first",)


class Third(Tracked):
    requires = ("second",)


def test_a_failing_startup_hook_names_its_plugin_and_shuts_down_what_started() -> None:
    log: list[str] = []
    app = App([First(log), Second(log, fail=True), Third(log)], headless=True)
    app.add_system(recorder(log, "STARTUP"), Stage.STARTUP)
    app.add_system(recorder(log, "SHUTDOWN"), Stage.SHUTDOWN)
    with pytest.raises(PluginLoadError, match=r"'second'.*sinewy_startup.*no device"):
        app.run(frames=3)
    assert log == ["first up", "first down"]  # neither third's hooks nor any system ran
    with pytest.raises(RuntimeError, match="shut down"):
        app.run(frames=1)


def test_a_failing_startup_system_still_shuts_down() -> None:
    log: list[str] = []
    app = App([First(log)], headless=True)

    def boom(app: App) -> None:
        raise RuntimeError("bad level file")

    app.add_system(boom, Stage.STARTUP)
    app.add_system(recorder(log, "SH"), Stage.SHUTDOWN)
    with pytest.raises(RuntimeError, match="bad level file"):
        app.update()
    assert log == ["first up", "SH0", "first down"]


def test_an_app_whose_build_failed_cannot_run_half_built() -> None:
    built: list[str] = []

    class Broken(Plugin):
        @hookimpl
        def sinewy_build(self, app: App) -> None:
            raise RuntimeError("bad config")

    class Later(Plugin):
        requires = ("broken",)

        @hookimpl
        def sinewy_build(self, app: App) -> None:
            built.append("later")

    app = App([Broken(), Later()], headless=True)
    with pytest.raises(PluginLoadError, match="bad config"):
        app.run(frames=1)
    with pytest.raises(RuntimeError, match="build failed"):
        app.run(frames=1)
    assert built == []


def test_a_missing_plugin_can_be_added_and_the_build_retried() -> None:
    log: list[str] = []
    app = App([Second(log)], headless=True)
    with pytest.raises(MissingPluginError):
        app.build()
    app.add_plugin(First(log))
    app.run(frames=1)
    assert log == ["first up", "second up", "second down", "first down"]


def test_entities_deleted_through_esper_leave_the_world_after_the_stage() -> None:
    app = App(headless=True)
    app.spawn(Position(1.0))
    seen: list[int] = []

    def kill(app: App) -> None:
        for entity, _ in esper.get_component(Position):
            seen.append(entity)
            esper.delete_entity(entity)  # deferred, as esper does inside its processors

    app.add_system(kill)
    app.run(frames=3)
    assert len(seen) == 1
    with app.use_world():
        assert esper.get_component(Position) == []


def test_a_fixed_step_set_at_startup_keeps_headless_runs_one_step_per_frame() -> None:
    app = App(headless=True)

    def slower(app: App) -> None:
        app.time.fixed_dt = 1 / 30

    app.add_system(slower, Stage.STARTUP)
    app.run(frames=4)
    assert app.time.step == 4
    assert app.time.elapsed == pytest.approx(4 / 30)


def test_despawn_cleans_the_tables_of_an_entity_esper_already_deleted() -> None:
    app = App(headless=True)
    bodies = app.table("bodies", {"mass": ((), np.float32)})
    entity = app.spawn(Position())
    bodies.add(entity, mass=1)

    def kill(app: App) -> None:
        esper.delete_entity(entity)

    app.add_system(kill)
    app.update()  # the stage ended: esper removed the entity; its row is still there
    app.despawn(entity)
    assert entity not in bodies
    with pytest.raises(KeyError, match="no entity 12345"):
        app.despawn(12345)


def test_shutdown_called_from_a_system_ends_the_run_after_that_frame() -> None:
    log: list[str] = []
    app = App([First(log)], headless=True)

    def quit_now(app: App) -> None:
        if app.time.frame == 1:
            app.shutdown()

    app.add_system(quit_now)
    app.add_system(recorder(log, "R"), Stage.RENDER)
    app.run(frames=10)
    assert log == ["first up", "R0", "first down", "R1"]
    assert app.time.frame == 2


def test_despawn_after_a_deferred_esper_delete_in_the_same_stage() -> None:
    app = App(headless=True)
    bodies = app.table("bodies", {"mass": ((), np.float32)})
    doomed = app.spawn(Position())
    bodies.add(doomed, mass=1)

    def kill_twice(app: App) -> None:
        if app.time.frame == 0:
            esper.delete_entity(doomed)
            app.despawn(doomed)  # the stage's end must not trip over the pending delete

    app.add_system(kill_twice)
    app.run(frames=2)
    assert doomed not in bodies
    with app.use_world():
        assert not esper.entity_exists(doomed)


# systems are checked when added ----------------------------------------------------------


class Mover:
    def step(self, app: App) -> None:
        pass

    def __call__(self, app: App) -> None:
        pass


def test_a_system_that_cannot_take_the_app_is_refused_when_added() -> None:
    import functools

    app = App(headless=True)

    def two(app: App, speed: float) -> None:
        pass

    def none() -> None:
        pass

    for bad, why in ((two, "missing a required argument: 'speed'"),
                     (none, "too many positional arguments"),
                     (Mover.step, "missing a required argument: 'app'")):
        with pytest.raises(TypeError) as caught:
            app.add_system(bad, Stage.UPDATE)
        message = str(caught.value)
        assert message.startswith(f"App.add_system: {__name__}.") and why in message
        assert "cannot be called as f(app)" in message
    for good in (lambda app: None, functools.partial(two, speed=2.0), Mover().step, Mover(),
                 lambda *args: None, lambda app, extra=1: None, print):
        app.add_system(good, Stage.UPDATE)
    assert len(app.systems(Stage.UPDATE)) == 7
    app.run(frames=1)


# files of the game ------------------------------------------------------------------------


def test_resolve_path_looks_in_shipped_folders_then_the_game_folder(
    tmp_path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sinewy.core.app import resolve_path
    from sinewy.core.paths import MissingFileError

    shipped, game, elsewhere = tmp_path / "shipped", tmp_path / "game", tmp_path / "elsewhere"
    for folder in (shipped, game, elsewhere):
        folder.mkdir()
    (shipped / "common.txt").write_text("shipped")
    (game / "common.txt").write_text("game")
    (game / "sub").mkdir()
    (game / "sub" / "own.txt").write_text("own")
    monkeypatch.chdir(elsewhere)
    app = App(headless=True, game_dir=game)
    assert app.resolve_path("common.txt", shipped=[shipped]) == shipped / "common.txt"
    assert app.resolve_path("sub/own.txt", shipped=[shipped]) == game / "sub" / "own.txt"
    assert app.resolve_path(game / "common.txt") == game / "common.txt"
    with pytest.raises(MissingFileError) as caught:
        app.resolve_path("gone.png", shipped=[shipped], what="texture")
    assert str(caught.value) == (
        f"texture 'gone.png' not found; looked for {shipped / 'gone.png'}, {game / 'gone.png'}"
    )
    assert isinstance(caught.value, FileNotFoundError)
    assert caught.value.looked == [shipped / "gone.png", game / "gone.png"]
    (elsewhere / "here.txt").write_text("cwd")
    assert resolve_path("here.txt") == elsewhere / "here.txt"  # no App in use: the current folder
    with app.use_world():  # the App in use: its game folder
        assert App.current() is app
        assert resolve_path("sub/own.txt") == game / "sub" / "own.txt"
        with pytest.raises(MissingFileError, match=r"looked for .*game/here\.txt$"):
            resolve_path("here.txt")
    assert App.current() is None
    seen = []
    app.add_system(lambda app: seen.append(resolve_path("common.txt")), Stage.UPDATE)
    app.run(frames=1)
    assert seen == [game / "common.txt"]


# a missing resource says who inserts it ------------------------------------------------------


def test_a_missing_resource_names_its_plugin_and_when_it_is_inserted() -> None:
    from sinewy_thirdparty_example import ExamplePlugin, FrameCounter

    app = App([ExamplePlugin()], headless=True)
    with pytest.raises(MissingResourceError) as caught:
        app.resource(FrameCounter)  # in setup: before the plugins build
    message = str(caught.value)
    assert message.startswith(
        "App has no FrameCounter resource yet: plugin 'thirdparty-example' "
        "(sinewy-thirdparty-example) inserts it"
    )
    assert "plugins insert their resources when the App is built, after setup(app) ran" in message
    assert "app.add_system(fn, Stage.STARTUP)" in message
    seen = []
    app.add_system(lambda app: seen.append(app.resource(FrameCounter).frames), Stage.STARTUP)
    app.run(frames=1)
    assert seen == [0]  # in a STARTUP system it is there

    bare = App(headless=True)
    with pytest.raises(MissingResourceError) as caught:
        bare.resource(FrameCounter)
    assert str(caught.value).startswith(
        "App has no FrameCounter resource: it comes from plugin 'thirdparty-example' "
        "(sinewy-thirdparty-example), which this App does not have: add it"
    )
    bare.build()
    with pytest.raises(MissingResourceError) as caught:
        bare.resource(Position)
    assert str(caught.value) == "App has no Position resource (inserted: Time)"
