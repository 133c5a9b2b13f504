"""The App: one esper world, ordered stages of systems, a fixed-timestep clock, game states,
resources, events, column tables, and the plugins that fill them.

    app = App(plugins=[DefaultPlugins()])       # or App(discover=True)
    app.add_system(move, Stage.UPDATE)          # move(app) -> None
    app.run(frames=120)

The frame: pending state changes (``OnExit``/``OnEnter`` systems); INPUT once; UPDATE
0..``max_steps`` times, one per ``fixed_dt`` of accumulated clock time (the spiral-of-death clamp
drops the backlog past that); COLLISION, ANIMATION and RENDER once, with ``time.alpha`` the
fraction of a step left over (interpolate between the last two states by it). Headless Apps use
a fixed clock (one step per frame, deterministic), others the wall clock.

Game code imports ``App``, ``Stage``, ``Order``, ``OnEnter``, ``OnExit``, ``in_state``,
``DespawnOnExit``, ``Time`` and ``Window`` from here; plugins' names (``Plugin``, ``hookimpl``,
the plugin sets and errors) come from ``sinewy.core.plugin``.
"""

from __future__ import annotations

import enum
import itertools
import os
import time
import weakref
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, TypeVar

import esper
import pluggy
from sinewy.core import plugin as _plugin
from sinewy.core import registry as _registry
from sinewy.core import world as _world
from sinewy.core.alloc import Arena
from sinewy.core.blas import pin_blas_threads
from sinewy.core.clock import Clock, FixedClock, RealClock, Time
from sinewy.core.columns import ColumnSpec, Table, normalise_columns
from sinewy.core.events import Events
from sinewy.core.paths import find_file
from sinewy.core.profile import FrameProfile
from sinewy.core.resources import MissingResourceError, missing_resource
from sinewy.core.schedule import (
    Condition,
    OnEnter,
    OnExit,
    Order,
    Schedule,
    Stage,
    System,
    SystemEntry,
    Systems,
    check_order,
    check_schedule,
    check_system,
)
from sinewy.core.signals import stop_on_signals
from sinewy.core.states import DespawnOnExit, States, in_state

__all__ = [
    "App",
    "DespawnOnExit",
    "MissingResourceError",
    "OnEnter",
    "OnExit",
    "Order",
    "Stage",
    "System",
    "Time",
    "Window",
    "in_state",
    "resolve_path",
]

T = TypeVar("T")
ARENA_CAPACITY = 1 << 22
_world_ids = itertools.count(1)
_current: ContextVar[App | None] = ContextVar("sinewy_current_app", default=None)


@dataclass
class Window:
    """The window (a resource inserted by the render plugin): the glfw handle (None headless) and
    the framebuffer size in pixels."""

    handle: Any = None
    width: int = 0
    height: int = 0


class App:
    """One game: its world, systems, states, resources, events, tables and plugins.

    ``plugins``: ``Plugin`` instances or classes, or ``PluginGroup`` sets; ``discover=True`` adds
    ``DefaultPlugins()`` (every installed plugin). The core plugin is always present.
    ``max_steps`` caps the UPDATE steps of one frame; ``clock`` replaces the default clock
    (``FixedClock`` when headless, else ``RealClock``); ``arena`` the default arena;
    ``game_dir`` the folder that relative game files resolve against (``resolve_path``;
    ``sinewy run`` sets it to the game's folder).
    """

    def __init__(
        self,
        plugins: Iterable[_plugin.Plugin | type[_plugin.Plugin] | _plugin.PluginGroup]
        | None = None,
        *,
        discover: bool = False,
        fixed_dt: float = 1 / 60,
        headless: bool = False,
        max_steps: int = 5,
        clock: Clock | None = None,
        arena: Arena | None = None,
        game_dir: str | os.PathLike[str] | None = None,
    ) -> None:
        if not fixed_dt > 0:
            raise ValueError(f"App: fixed_dt must be > 0 seconds, got {fixed_dt!r}")
        if max_steps < 1:
            raise ValueError(f"App: max_steps must be >= 1, got {max_steps!r}")
        pin_blas_threads()  # SINEWY_BLAS_THREADS (sinewy.core.blas)
        self.headless = headless
        self.max_steps = max_steps
        self.clock = clock
        self.game_dir = None if game_dir is None else Path(game_dir)
        self.time = Time(fixed_dt=fixed_dt)
        self.world = f"sinewy-app-{next(_world_ids)}"
        weakref.finalize(self, _forget_world, self.world)
        self._plugins = _registry.AppPlugins()
        self.plugin_manager: pluggy.PluginManager = self._plugins.manager
        """The App's one pluggy manager: its plugins, registered so that a hook call runs them
        in the order of ``app.plugins`` (requirement order once built)."""
        self._arena = arena
        self._systems = Systems()
        self._adding_for: str | None = None  # the plugin whose build is adding systems
        self._states = States()
        self._resources: dict[type, Any] = {Time: self.time}
        self._tables: dict[str, Table] = {}
        self._events = Events()
        self._running_system: System | None = None
        self._state = "new"  # new -> built -> running -> stopped; or failed (the build raised)
        self._started: list[_plugin.Plugin] = []  # plugins whose sinewy_startup ran (or none)
        self._exit = False
        self.profile: FrameProfile | None = None
        """Set to a ``FrameProfile`` to time every system and frame (``sinewy run --profile``)."""
        self.stop_signal: int | None = None
        """The signal (SIGTERM, SIGINT) that stopped the run at a frame boundary, if one did."""
        self._accumulator = 0.0
        self._plugins.add(_plugin.CorePlugin(), replace=False)
        if discover:
            self.add_plugin(_plugin.DefaultPlugins())
        for plugin in plugins or ():
            self.add_plugin(plugin)

    @staticmethod
    def current() -> App | None:
        """The App whose world is in use (inside its ``run``, ``update``, build and hooks, a
        ``use_world()`` block, and a game's ``setup`` under ``sinewy run``), else None."""
        return _current.get()

    # plugins -----------------------------------------------------------------------------

    def add_plugin(
        self,
        plugin: _plugin.Plugin | type[_plugin.Plugin] | _plugin.PluginGroup | _plugin.BuildFn,
    ) -> None:
        """Add a plugin (instance or class), a set of them, or a bare function ``fn(app)`` (a
        build-only plugin named after the function), before the App is built.

        A plugin added on its own replaces the one of the same name when their classes are
        related (so ``App([DefaultPlugins(), RenderPlugin(1280, 720)])`` keeps the configured
        one, and a game's ``class MyInput(InputPlugin)`` replaces the installed input plugin),
        while a set's member never replaces one already there. An unrelated class under a taken
        name is a ``PluginError``.
        """
        if self._state != "new":
            raise RuntimeError(f"App: add plugins before the App is built (adding {plugin!r})")
        if isinstance(plugin, _plugin.PluginGroup):
            for member in plugin.plugins():
                self._plugins.add(member, replace=False)
        elif not isinstance(plugin, _plugin.Plugin) and not (
            isinstance(plugin, type) and issubclass(plugin, _plugin.Plugin)
        ):
            self._plugins.add(_plugin.FunctionPlugin(plugin), replace=True)
        else:
            self._plugins.add(plugin, replace=True)

    @property
    def plugins(self) -> list[_plugin.Plugin]:
        """The plugins, in requirement order once built (else as added)."""
        return self._plugins.plugins

    def plugin(self, name: str) -> _plugin.Plugin:
        """The plugin called ``name``."""
        return self._plugins.get(name)

    def build(self) -> None:
        """Order the plugins by their requirements and run their ``sinewy_build`` (once; ``run``
        does it). ``MissingPluginError`` / ``PluginCycleError`` / ``PluginLoadError``.

        After a missing requirement or a cycle the App can be fixed (``add_plugin``) and built
        again; after a ``sinewy_build`` failed, the half-built App refuses to run."""
        if self._state == "failed":
            raise RuntimeError("App: its build failed; make a new App")
        if self._state != "new":
            return
        ordered = self._plugins.order()
        self._state = "built"
        try:
            with self.use_world():
                for plugin, build in _registry.hook_impls(self.plugin_manager, "sinewy_build",
                                                        ordered):
                    try:
                        with self.adding_systems_for(plugin.name):
                            build(app=self)
                    except Exception as exc:
                        raise _plugin.PluginLoadError.in_hook(plugin, "sinewy_build", exc) from exc
            try:  # every hook implementation has a spec now (plugins may add specs in build)
                self.plugin_manager.check_pending()
            except pluggy.PluginValidationError as exc:
                raise _plugin.PluginLoadError.invalid(exc.plugin, exc) from exc
        except BaseException:
            self._state = "failed"
            raise

    # systems and states -------------------------------------------------------------------

    def add_system(
        self,
        system: System,
        stage: Schedule = Stage.UPDATE,
        *,
        order: Order = Order.DEFAULT,
        run_if: Condition | None = None,
    ) -> System:
        """Run ``system(app)`` in ``stage`` (a ``Stage``, or ``OnEnter(state)`` /
        ``OnExit(state)``), at the ``order`` label within it, only while ``run_if(app)`` is true
        (such as ``in_state(Screen.PLAYING)``); returns ``system``. Systems with the same label
        run in the order they were added. A function that cannot be called as ``system(app)``
        is a ``TypeError`` here, not at the first frame."""
        schedule = check_schedule("App.add_system", stage)
        check_system("App.add_system", system)
        order = check_order("App.add_system", order)
        if run_if is not None:
            check_system("App.add_system: run_if", run_if)
        self._systems.add(SystemEntry(system, schedule, order, self._adding_for, run_if))
        return system

    def systems(self, stage: Schedule) -> list[System]:
        """The systems of ``stage`` in run order."""
        return [entry.system for entry in self._systems.of(stage)]

    def system_entries(self) -> dict[Schedule, list[SystemEntry]]:
        """Every schedule's systems in run order, with their labels, conditions and plugins:
        the stages in frame order, then the state schedules (``sinewy run --list-systems``)."""
        return {schedule: list(self._systems.of(schedule))
                for schedule in self._systems.schedules()}

    @contextmanager
    def adding_systems_for(self, plugin: str | None) -> Iterator[None]:
        """Systems added in the block are listed as ``plugin``'s (the build does it for each
        plugin; ``sinewy run`` for the game's ``setup``)."""
        previous, self._adding_for = self._adding_for, plugin
        try:
            yield
        finally:
            self._adding_for = previous

    def init_state(self, state: enum.Enum) -> None:
        """Make ``type(state)`` (an ``Enum``) a state of the App, starting at ``state``: entered
        (its ``OnEnter`` systems run) at the start of the first frame."""
        self._states.init(state)

    def state(self, kind: type[T]) -> T:
        """The current state of the ``Enum`` type ``kind``."""
        return self._states.current(kind)

    def set_state(self, state: enum.Enum) -> None:
        """Change to ``state`` when the next frame starts (the last request of a frame wins; the
        current state again leaves and re-enters it)."""
        self._states.set(state)

    # resources, events, tables, entities, files -------------------------------------------

    def insert_resource(self, resource: Any, as_type: type | None = None) -> None:
        """Store the singleton ``resource`` under its type (or ``as_type``), replacing any."""
        self._resources[as_type or type(resource)] = resource

    def resource(self, kind: type[T]) -> T:
        """The resource of type ``kind``; ``MissingResourceError`` when none was inserted, saying
        which plugin inserts it and when."""
        try:
            return self._resources[kind]
        except KeyError:
            raise MissingResourceError(
                missing_resource(kind, self.plugins, self._resources, self._state)
            ) from None

    def has_resource(self, kind: type) -> bool:
        """Whether a resource of type ``kind`` was inserted."""
        return kind in self._resources

    def send(self, event: Any) -> None:
        """Send ``event``; ``read(type(event))`` sees it this frame and the next."""
        self._events.send(event)

    def read(self, kind: type[T]) -> list[T]:
        """Events of exactly type ``kind`` sent this frame or the previous one. Inside a system,
        each call returns only the events that system has not read yet."""
        return self._events.read(kind, self._running_system)

    @property
    def arena(self) -> Arena:
        """The App's shared arena (made on first use)."""
        if self._arena is None:
            self._arena = Arena(ARENA_CAPACITY, growable=True)
        return self._arena

    def table(
        self, name: str, columns: dict[str, ColumnSpec] | None = None, capacity: int = 1024
    ) -> Table:
        """The table called ``name``, made from ``columns`` (from ``app.arena``) the first time.
        Asking again with different columns is an error."""
        table = self._tables.get(name)
        if table is None:
            if columns is None:
                raise KeyError(f"App has no table {name!r}; pass its columns to make it")
            table = self._tables[name] = Table(self.arena, columns, capacity, name=name)
        elif columns is not None and normalise_columns(columns, name) != table.columns:
            raise ValueError(
                f"table {name!r} exists with columns {table.columns}, asked for {columns}"
            )
        return table

    @property
    def tables(self) -> dict[str, Table]:
        """Every table by name."""
        return dict(self._tables)

    def spawn(self, *components: Any) -> int:
        """A new entity in the App's world with ``components``."""
        with self.use_world():
            return esper.create_entity(*components)

    def query(self, *kinds: type) -> list[Any]:
        """The entities that have every component type of ``kinds``, as a new list (despawning
        while looping over it is safe): ``[(entity, a)]`` for one type, ``[(entity, (a, b))]``
        for several, in esper's order."""
        with self.use_world():
            return _world.query(kinds)

    def entities(self) -> list[int]:
        """Every entity of the App's world (a new list)."""
        with self.use_world():
            return _world.entities()

    def single(self, kind: type[T], default: Any = _world.MISSING) -> tuple[int, T]:
        """``(entity, component)`` of the one entity with a ``kind`` component; ``default``
        when there is none (given), else a ``LookupError`` (also when there are several)."""
        with self.use_world():
            return _world.single(kind, default)

    def get(self, entity: int, kind: type[T], default: Any = _world.MISSING) -> T:
        """The ``kind`` component of ``entity``; ``default`` when it has none or is gone
        (given), else a ``KeyError`` naming both."""
        with self.use_world():
            return _world.get(entity, kind, default)

    def despawn(self, entity: int) -> None:
        """Delete ``entity`` and its descendants (the entities of the children of its
        ``TreeNode`` components, such as a spawned asset's Transforms) from the world and from
        every table holding them (also when esper already deleted them); ``KeyError`` when
        neither has ``entity``."""
        with self.use_world():
            _world.despawn(entity, self._tables.values())

    @contextmanager
    def use_world(self) -> Iterator[str]:
        """Switch esper to the App's world for the block (then back to the previous one); the
        App is ``App.current()`` inside."""
        previous = esper.current_world
        esper.switch_world(self.world)
        token = _current.set(self)
        try:
            yield self.world
        finally:
            _current.reset(token)
            esper.switch_world(previous)

    def resolve_path(
        self, path: str | os.PathLike[str], *, shipped: Iterable[Traversable | str] = (),
        what: str = "file",
    ) -> Path:
        """The file a game names by ``path``: an absolute path as it is; a relative one in each
        of the ``shipped`` folders (a plugin's own files, such as render's shaders), then in
        ``game_dir`` (the current folder when the App has none). ``MissingFileError`` (a
        ``FileNotFoundError``) names ``what`` and every place it looked."""
        return find_file(path, shipped=shipped, folder=self.game_dir, what=what)

    # the run --------------------------------------------------------------------------------

    def startup(self) -> None:
        """Build if needed, then ``sinewy_startup`` hooks and STARTUP systems (once).

        A hook that raises is a ``PluginLoadError`` naming its plugin; the plugins started
        before it are shut down. A STARTUP system that raises shuts the App down as a failing
        frame does. The default clock is made afterwards, from the ``fixed_dt`` then set."""
        if self._state == "running":
            return
        if self._state == "stopped":
            raise RuntimeError("App: this App has shut down; make a new one to run again")
        self.build()
        self._state = "running"
        startups = dict(_registry.hook_impls(self.plugin_manager, "sinewy_startup", self.plugins))
        try:
            with self.use_world():
                for plugin in self.plugins:
                    startup = startups.get(plugin)
                    if startup is not None:
                        try:
                            with self.adding_systems_for(plugin.name):
                                startup(app=self)
                        except Exception as exc:
                            raise _plugin.PluginLoadError.in_hook(
                                plugin, "sinewy_startup", exc
                            ) from exc
                    self._started.append(plugin)
                self._run(Stage.STARTUP)
        except BaseException:
            self.shutdown()
            raise
        if self.clock is None:
            self.clock = FixedClock(self.time.fixed_dt) if self.headless else RealClock()
        self.clock.start()

    def update(self) -> None:
        """Run one frame (starting up first if needed)."""
        self.startup()
        with self.use_world():
            self._frame()

    def run(self, frames: int | None = None) -> None:
        """Start up, run frames until ``exit()`` (or ``frames`` of them), then shut down, also
        when a system or hook raises. SIGTERM and SIGINT stop it at the next frame boundary
        (``sinewy.core.signals``), so the shutdown still saves what it saves."""
        if frames is not None and frames < 0:
            raise ValueError(f"App.run: frames must be >= 0, got {frames}")
        self.startup()
        try:
            with self.use_world(), stop_on_signals(self):
                count = itertools.count() if frames is None else range(frames)
                for _ in count:
                    if self._exit or self._state != "running":  # exit() or shutdown() called
                        break
                    self._frame()
        finally:
            self.shutdown()

    def exit(self) -> None:
        """Stop after the current frame."""
        self._exit = True

    def shutdown(self) -> None:
        """SHUTDOWN systems, then ``sinewy_shutdown`` hooks dependents first (once), of the
        plugins that started. Every hook runs even if one raises; the first error is raised
        afterwards. (SHUTDOWN systems are skipped when a plugin's startup failed, as the
        STARTUP systems were.) Called from a system, it shuts down at once and ``run`` stops
        after the frame; ``exit()`` is the gentler way, shutting down after the frame."""
        if self._state != "running":
            return
        self._state = "stopped"
        errors: list[BaseException] = []
        with self.use_world():
            if len(self._started) == len(self.plugins):
                try:
                    self._run(Stage.SHUTDOWN)
                except Exception as exc:
                    errors.append(exc)
            hooks = _registry.hook_impls(
                self.plugin_manager, "sinewy_shutdown", reversed(self._started)
            )
            for _, shutdown in hooks:
                try:
                    shutdown(app=self)
                except Exception as exc:
                    errors.append(exc)
        if errors:
            raise errors[0]

    def _frame(self) -> None:
        if self.profile is None:
            self._frame_steps()
            return
        self.profile.begin_frame()
        self._frame_steps()
        self.profile.end_frame()

    def _frame_steps(self) -> None:
        time = self.time
        dt = self.clock.tick()
        time.dt = dt
        time.elapsed += dt
        time.count_fps()
        self._events.next_frame()
        self._states.apply(self, self._run)
        self._run(Stage.INPUT)
        self._accumulator += dt
        steps = 0
        while self._accumulator >= time.fixed_dt and steps < self.max_steps:
            self._run(Stage.UPDATE)
            self._accumulator -= time.fixed_dt
            steps += 1
            time.step += 1
        if self._accumulator >= time.fixed_dt:  # too far behind: drop the backlog
            self._accumulator %= time.fixed_dt
        time.frame_steps = steps
        time.alpha = self._accumulator / time.fixed_dt
        self._run(Stage.COLLISION)
        self._run(Stage.ANIMATION)
        self._run(Stage.RENDER)
        time.frame += 1

    def _run(self, schedule: Schedule) -> None:
        entries = self._systems.of(schedule)
        if not entries:
            return
        profile = self.profile
        try:
            for entry in entries:
                if entry.run_if is not None and not entry.run_if(self):
                    continue
                self._running_system = entry.system
                if profile is None:
                    entry.system(self)
                    continue
                start = time.perf_counter()
                entry.system(self)
                profile.add(schedule.name if isinstance(schedule, Stage) else str(schedule),
                            entry.name, entry.plugin or "-", time.perf_counter() - start)
        finally:
            self._running_system = None
            esper.clear_dead_entities()  # what esper.process does: deferred deletes take effect


def resolve_path(
    path: str | os.PathLike[str], *, shipped: Iterable[Traversable | str] = (),
    what: str = "file",
) -> Path:
    """``App.resolve_path`` of the App in use (``App.current()``), for code that has no App at
    hand (render's ``Shader`` and ``Texture.from_file``); outside any App, relative paths look
    in the ``shipped`` folders and then the current folder."""
    app = App.current()
    return find_file(path, shipped=shipped, folder=None if app is None else app.game_dir, what=what)


def _forget_world(name: str) -> None:
    """Drop a collected App's esper world (unless it is, oddly, still the current one)."""
    if name in esper.list_worlds() and name != esper.current_world:
        esper.delete_world(name)
