"""The App: one esper world, ordered stages of systems, a fixed-timestep clock, resources, events,
column tables, and the plugins that fill them.

    app = App(plugins=[DefaultPlugins()])       # or App(discover=True)
    app.add_system(move, Stage.UPDATE)          # move(app) -> None
    app.run(frames=120)

The frame: INPUT once; UPDATE 0..``max_steps`` times, one per ``fixed_dt`` of accumulated clock
time (the spiral-of-death clamp drops the backlog past that); COLLISION, ANIMATION and RENDER
once, with ``time.alpha`` the fraction of a step left over (interpolate between the last two
states by it). Headless Apps use a fixed clock (one step per frame, deterministic), others the
wall clock.
"""

from __future__ import annotations

import bisect
import enum
import itertools
import weakref
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

import esper
import pluggy
from sinewy.core.alloc import Arena
from sinewy.core.clock import Clock, FixedClock, RealClock
from sinewy.core.columns import ColumnSpec, Table, normalise_columns
from sinewy.core.hookspecs import hookimpl
from sinewy.core.plugin import (
    CorePlugin,
    DefaultPlugins,
    MissingPluginError,
    Plugin,
    PluginCycleError,
    PluginError,
    PluginGroup,
    PluginLoadError,
    hook_impls,
    make_plugin_manager,
    order_plugins,
)

__all__ = [
    "App",
    "MissingPluginError",
    "MissingResourceError",
    "Plugin",
    "PluginCycleError",
    "PluginError",
    "PluginLoadError",
    "Stage",
    "System",
    "Time",
    "Window",
    "hookimpl",
]

T = TypeVar("T")
System = Callable[["App"], None]
ARENA_CAPACITY = 1 << 22
_world_ids = itertools.count(1)


class Stage(enum.IntEnum):
    """Where a system runs. STARTUP and SHUTDOWN once per run, UPDATE once per fixed step, the
    others once per frame, in this order."""

    STARTUP = 0
    INPUT = 1
    UPDATE = 2
    COLLISION = 3
    ANIMATION = 4
    RENDER = 5
    SHUTDOWN = 6


@dataclass
class Time:
    """The clock as systems see it (a resource, also ``app.time``).

    ``dt``: seconds of the current frame; ``fixed_dt``: seconds of one UPDATE step (UPDATE
    systems advance by this); ``elapsed``: clock seconds since startup; ``frame``: index of the
    current frame (after a run: frames run); ``step``: fixed steps run so far; ``frame_steps``:
    steps in the current frame; ``alpha``: leftover fraction of a step in [0, 1) for render
    interpolation; ``fps``: frames per clock second over the last completed half second (0 before).
    """

    fixed_dt: float = 1 / 60
    dt: float = 0.0
    elapsed: float = 0.0
    frame: int = 0
    step: int = 0
    frame_steps: int = 0
    alpha: float = 0.0
    fps: float = 0.0


@dataclass
class Window:
    """The window (a resource inserted by the render plugin): the glfw handle (None headless) and
    the framebuffer size in pixels."""

    handle: Any = None
    width: int = 0
    height: int = 0


class MissingResourceError(KeyError):
    """``app.resource(T)`` for a type that was never inserted."""

    def __str__(self) -> str:
        return str(self.args[0])


_FPS_WINDOW = 0.5


class App:
    """One game: its world, systems, resources, events, tables and plugins.

    ``plugins``: ``Plugin`` instances or classes, or ``PluginGroup`` sets; ``discover=True`` adds
    ``DefaultPlugins()`` (every installed plugin). The core plugin is always present.
    ``max_steps`` caps the UPDATE steps of one frame; ``clock`` replaces the default clock
    (``FixedClock`` when headless, else ``RealClock``); ``arena`` the default arena.
    """

    def __init__(
        self,
        plugins: Iterable[Plugin | type[Plugin] | PluginGroup] | None = None,
        *,
        discover: bool = False,
        fixed_dt: float = 1 / 60,
        headless: bool = False,
        max_steps: int = 5,
        clock: Clock | None = None,
        arena: Arena | None = None,
    ) -> None:
        if not fixed_dt > 0:
            raise ValueError(f"App: fixed_dt must be > 0 seconds, got {fixed_dt!r}")
        if max_steps < 1:
            raise ValueError(f"App: max_steps must be >= 1, got {max_steps!r}")
        self.headless = headless
        self.max_steps = max_steps
        self.clock = clock
        self.time = Time(fixed_dt=fixed_dt)
        self.world = f"sinewy-app-{next(_world_ids)}"
        weakref.finalize(self, _forget_world, self.world)
        self.plugin_manager: pluggy.PluginManager | None = None
        self._arena = arena
        self._plugins: dict[str, Plugin] = {}
        self._ordered: list[Plugin] = []
        self._systems: dict[Stage, list[System]] = {stage: [] for stage in Stage}
        self._system_keys: dict[Stage, list[tuple[int, int]]] = {stage: [] for stage in Stage}
        self._resources: dict[type, Any] = {Time: self.time}
        self._tables: dict[str, Table] = {}
        self._events: dict[type, list[tuple[int, Any]]] = {}
        self._last_events: dict[type, list[tuple[int, Any]]] = {}
        self._event_seq = 0
        self._cursors: dict[tuple[Any, type], int] = {}
        self._running_system: System | None = None
        self._state = "new"  # new -> built -> running -> stopped; or failed (the build raised)
        self._started: list[Plugin] = []  # plugins whose sinewy_startup ran (or who have none)
        self._exit = False
        self._accumulator = 0.0
        self._fps_frames = 0
        self._fps_time = 0.0
        self._add(CorePlugin(), replace=False)
        if discover:
            self.add_plugin(DefaultPlugins())
        for plugin in plugins or ():
            self.add_plugin(plugin)

    # plugins -----------------------------------------------------------------------------

    def add_plugin(self, plugin: Plugin | type[Plugin] | PluginGroup) -> None:
        """Add a plugin (instance or class) or a set of them, before the App is built.

        A plugin added on its own replaces an earlier one of the same class (so
        ``App([DefaultPlugins(), RenderPlugin(1280, 720)])`` keeps the configured one), while a
        set's member never replaces one already there. Another class under a taken name is an
        error.
        """
        if self._state != "new":
            raise RuntimeError(f"App: add plugins before the App is built (adding {plugin!r})")
        if isinstance(plugin, PluginGroup):
            for member in plugin.plugins():
                self._add(member, replace=False)
        else:
            self._add(plugin, replace=True)

    def _add(self, plugin: Plugin | type[Plugin], *, replace: bool) -> None:
        if isinstance(plugin, type) and issubclass(plugin, Plugin):
            plugin = plugin()
        if not isinstance(plugin, Plugin):
            raise TypeError(f"App.add_plugin: expected a Plugin or PluginGroup, got {plugin!r}")
        present = self._plugins.get(plugin.name)
        if present is not None and type(present) is not type(plugin):
            raise PluginError(
                f"two plugins are named {plugin.name!r}: {present!r} from "
                f"{present.distribution or '?'} and {plugin!r} from {plugin.distribution or '?'}"
            )
        if present is None or replace:
            self._plugins[plugin.name] = plugin

    @property
    def plugins(self) -> list[Plugin]:
        """The plugins, in requirement order once built (else as added)."""
        return list(self._ordered or self._plugins.values())

    def plugin(self, name: str) -> Plugin:
        """The plugin called ``name``."""
        try:
            return self._plugins[name]
        except KeyError:
            raise KeyError(f"App has no plugin {name!r}; it has {list(self._plugins)}") from None

    def build(self) -> None:
        """Order the plugins by their requirements and run their ``sinewy_build`` (once; ``run``
        does it). ``MissingPluginError`` / ``PluginCycleError`` / ``PluginLoadError``.

        After a missing requirement or a cycle the App can be fixed (``add_plugin``) and built
        again; after a ``sinewy_build`` failed, the half-built App refuses to run."""
        if self._state == "failed":
            raise RuntimeError("App: its build failed; make a new App")
        if self._state != "new":
            return
        ordered = order_plugins(list(self._plugins.values()))
        self.plugin_manager = make_plugin_manager(ordered)
        self._ordered = ordered
        self._state = "built"
        try:
            with self.use_world():
                for plugin, build in hook_impls(self.plugin_manager, "sinewy_build", ordered):
                    try:
                        build(app=self)
                    except Exception as exc:
                        raise PluginLoadError.in_hook(plugin, "sinewy_build", exc) from exc
            try:  # every hook implementation has a spec now (plugins may add specs in build)
                self.plugin_manager.check_pending()
            except pluggy.PluginValidationError as exc:
                raise PluginLoadError.invalid(exc.plugin, exc) from exc
        except BaseException:
            self._state = "failed"
            raise

    # systems, resources, events, tables, entities -----------------------------------------

    def add_system(self, system: System, stage: Stage = Stage.UPDATE, *, order: int = 0) -> System:
        """Run ``system(app)`` in ``stage``; returns it. Within a stage systems run by ascending
        ``order``, then in the order they were added (say ``order=100`` for a system that must
        see what every ordinary system of the stage did)."""
        if not isinstance(stage, Stage):
            raise TypeError(f"App.add_system: stage must be a Stage, got {stage!r}")
        if not callable(system):
            raise TypeError(f"App.add_system: expected a function system(app), got {system!r}")
        keys = self._system_keys[stage]
        key = (order, len(keys))
        at = bisect.bisect(keys, key)
        keys.insert(at, key)
        systems = list(self._systems[stage])  # a new list: a stage being run keeps its own
        systems.insert(at, system)
        self._systems[stage] = systems
        return system

    def systems(self, stage: Stage) -> list[System]:
        """The systems of ``stage`` in run order."""
        return list(self._systems[stage])

    def insert_resource(self, resource: Any, as_type: type | None = None) -> None:
        """Store the singleton ``resource`` under its type (or ``as_type``), replacing any."""
        self._resources[as_type or type(resource)] = resource

    def resource(self, kind: type[T]) -> T:
        """The resource of type ``kind``; ``MissingResourceError`` when none was inserted."""
        try:
            return self._resources[kind]
        except KeyError:
            names = ", ".join(sorted(t.__name__ for t in self._resources))
            raise MissingResourceError(
                f"App has no {kind.__name__} resource (inserted: {names})"
            ) from None

    def has_resource(self, kind: type) -> bool:
        """Whether a resource of type ``kind`` was inserted."""
        return kind in self._resources

    def send(self, event: Any) -> None:
        """Send ``event``; ``read(type(event))`` sees it this frame and the next."""
        self._event_seq += 1
        self._events.setdefault(type(event), []).append((self._event_seq, event))

    def read(self, kind: type[T]) -> list[T]:
        """Events of exactly type ``kind`` sent this frame or the previous one. Inside a system,
        each call returns only the events that system has not read yet."""
        sent = [*self._last_events.get(kind, ()), *self._events.get(kind, ())]
        reader = self._running_system
        if reader is None:
            return [event for _, event in sent]
        key = (reader, kind)
        seen = self._cursors.get(key, 0)
        self._cursors[key] = self._event_seq
        return [event for seq, event in sent if seq > seen]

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

    def despawn(self, entity: int) -> None:
        """Delete ``entity`` from the world and from every table holding it (also when esper
        already deleted it); ``KeyError`` when neither has it."""
        found = True
        with self.use_world():
            try:
                esper.components_for_entity(entity)
            except KeyError:
                found = False
            else:  # deferred (a no-op if esper.delete_entity already was), then done now
                esper.delete_entity(entity)
                esper.clear_dead_entities()
        for table in self._tables.values():
            if entity in table:
                table.remove(entity)
                found = True
        if not found:
            raise KeyError(f"App.despawn: no entity {entity} in the world or any table")

    @contextmanager
    def use_world(self) -> Iterator[str]:
        """Switch esper to the App's world for the block (then back to the previous one)."""
        previous = esper.current_world
        esper.switch_world(self.world)
        try:
            yield self.world
        finally:
            esper.switch_world(previous)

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
        startups = dict(hook_impls(self.plugin_manager, "sinewy_startup", self._ordered))
        try:
            with self.use_world():
                for plugin in self._ordered:
                    startup = startups.get(plugin)
                    if startup is not None:
                        try:
                            startup(app=self)
                        except Exception as exc:
                            raise PluginLoadError.in_hook(plugin, "sinewy_startup", exc) from exc
                    self._started.append(plugin)
                self._run_stage(Stage.STARTUP)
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
        when a system or hook raises."""
        if frames is not None and frames < 0:
            raise ValueError(f"App.run: frames must be >= 0, got {frames}")
        self.startup()
        try:
            with self.use_world():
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
            if len(self._started) == len(self._ordered):
                try:
                    self._run_stage(Stage.SHUTDOWN)
                except Exception as exc:
                    errors.append(exc)
            hooks = hook_impls(self.plugin_manager, "sinewy_shutdown", reversed(self._started))
            for _, shutdown in hooks:
                try:
                    shutdown(app=self)
                except Exception as exc:
                    errors.append(exc)
        if errors:
            raise errors[0]

    def _frame(self) -> None:
        time = self.time
        dt = self.clock.tick()
        time.dt = dt
        time.elapsed += dt
        self._count_fps(dt)
        self._last_events, self._events = self._events, {}
        self._run_stage(Stage.INPUT)
        self._accumulator += dt
        steps = 0
        while self._accumulator >= time.fixed_dt and steps < self.max_steps:
            self._run_stage(Stage.UPDATE)
            self._accumulator -= time.fixed_dt
            steps += 1
            time.step += 1
        if self._accumulator >= time.fixed_dt:  # too far behind: drop the backlog
            self._accumulator %= time.fixed_dt
        time.frame_steps = steps
        time.alpha = self._accumulator / time.fixed_dt
        self._run_stage(Stage.COLLISION)
        self._run_stage(Stage.ANIMATION)
        self._run_stage(Stage.RENDER)
        time.frame += 1

    def _count_fps(self, dt: float) -> None:
        self._fps_frames += 1
        self._fps_time += dt
        if self._fps_time >= _FPS_WINDOW:
            self.time.fps = self._fps_frames / self._fps_time
            self._fps_frames, self._fps_time = 0, 0.0

    def _run_stage(self, stage: Stage) -> None:
        systems = self._systems[stage]
        if not systems:
            return
        try:
            for system in systems:
                self._running_system = system
                system(self)
        finally:
            self._running_system = None
            esper.clear_dead_entities()  # what esper.process does: deferred deletes take effect


def _forget_world(name: str) -> None:
    """Drop a collected App's esper world (unless it is, oddly, still the current one)."""
    if name in esper.list_worlds() and name != esper.current_world:
        esper.delete_world(name)
