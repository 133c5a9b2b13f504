"""Plugins: the ``Plugin`` base class and the ``hookimpl`` marker, entry-point discovery,
requirement order, plugin sets, the plugin errors, and ``CorePlugin`` (the ``core`` entry point).

This module is the one import home of ``Plugin``, ``hookimpl``, the sets (``DefaultPlugins``,
``MinimalPlugins``) and the errors::

    from sinewy.core.plugin import Plugin, hookimpl

A plugin is a ``Plugin`` subclass whose hook implementations are methods marked ``@hookimpl``
(see ``sinewy.core.hookspecs``). It declares its ``name``, the pip ``distribution`` that provides
it (its ``version`` is read from that distribution's metadata) and the plugins it ``requires``.
Installed plugins are found through the entry-point group ``sinewy.plugins``; the entry-point
name is the plugin's name. Each App has one pluggy manager (``app.plugin_manager``); hooks are
called through it (``call_hook``), except build, startup and shutdown, which the App calls plugin
by plugin (``hook_impls``) so that a failure is pinned on its plugin.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from importlib import metadata
from importlib.metadata import EntryPoint, entry_points
from typing import TYPE_CHECKING, Any, NamedTuple, TypeAlias

import pluggy
from sinewy.core import hookspecs
from sinewy.core.hookspecs import PROJECT
from sinewy.core.schedule import check_system

if TYPE_CHECKING:
    from sinewy.core.app import App

GROUP = "sinewy.plugins"

hookimpl = pluggy.HookimplMarker(PROJECT)
"""Marks a ``Plugin`` method as the implementation of the ``sinewy_*`` hook of its name."""


class PluginError(Exception):
    """Base of the plugin errors; its message is one line that says what to do."""


class MissingPluginError(PluginError):
    """A plugin requires another that is not in the App (the message names the pip package)."""

    def __init__(self, message: str, *, plugin: str, requirement: Requirement) -> None:
        super().__init__(message)
        self.plugin = plugin
        self.requirement = requirement


class PluginCycleError(PluginError):
    """Plugin requirements form a cycle (the message spells it out: ``a -> b -> a``)."""


class PluginLoadError(PluginError):
    """A plugin failed to load: its entry point did not import, or its ``sinewy_build`` raised."""

    def __init__(self, message: str, *, plugin: str, distribution: str, reason: str) -> None:
        super().__init__(message)
        self.plugin = plugin
        self.distribution = distribution
        self.reason = reason  # the message without the plugin's name and distribution

    @classmethod
    def in_hook(cls, plugin: Plugin, hook: str, exc: Exception) -> PluginLoadError:
        """The error for ``plugin``'s implementation of ``hook`` raising ``exc``."""
        return cls(
            f"plugin {plugin.name!r} from {plugin.distribution or 'no distribution'} failed in "
            f"{hook}: {_one_line(exc)}",
            plugin=plugin.name,
            distribution=plugin.distribution,
            reason=f"{hook} raised {_one_line(exc)}",
        )

    @classmethod
    def invalid(cls, plugin: Plugin, exc: pluggy.PluginValidationError) -> PluginLoadError:
        """The error for ``plugin``'s hooks not fitting the hookspecs."""
        reason = " ".join(str(exc).split())
        return cls(
            f"plugin {plugin.name!r} from {plugin.distribution or 'no distribution'}: {reason}",
            plugin=plugin.name,
            distribution=plugin.distribution,
            reason=reason,
        )


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


class Requirement(NamedTuple):
    """A required plugin and the pip distribution that provides it."""

    name: str
    distribution: str

    @classmethod
    def parse(cls, spec: str | tuple[str, str]) -> Requirement:
        """``"render"`` (provided by ``sinewy-render``) or ``("physics", "acme-physics")``;
        ``TypeError`` for anything else."""
        if isinstance(spec, str) and spec:
            return cls(spec, f"sinewy-{spec}")
        if (
            isinstance(spec, tuple | list) and len(spec) == 2
            and all(isinstance(part, str) and part for part in spec)
        ):
            return cls(*spec)
        raise TypeError(
            f"requires entry {spec!r}: expected a plugin name or a (name, distribution) pair"
        )


class Plugin:
    """Base class of sinewy plugins; subclasses mark hook methods with ``@hookimpl``.

    Class attributes: ``name`` (a subclass of a plugin whose class body sets ``name`` keeps that
    name, so that it replaces that plugin in an App; else the class name, lower case, without
    ``Plugin``),
    ``distribution`` (the pip distribution that provides it; filled from the entry point when
    discovered and left empty), ``requires`` (plugin names, or ``(name, distribution)`` pairs
    where the distribution is not ``sinewy-<name>``). ``version`` is the
    installed version of ``distribution`` ("" when it has none), read on first use.
    """

    name: str = ""
    distribution: str = ""
    requires: tuple[str | tuple[str, str], ...] = ()

    _derived_name = True  # the name came from the class name (so subclasses derive their own)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            cls._derived_name = False
        elif cls._derived_name:
            cls.name = cls.__name__.removesuffix("Plugin").lower() or cls.__name__.lower()

    @property
    def version(self) -> str:
        """The installed version of ``distribution`` (from its package metadata), or ""."""
        return _installed_version(self.distribution) if self.distribution else ""

    @property
    def requirements(self) -> list[Requirement]:
        """``requires`` as ``Requirement`` pairs (a bare string is one name); ``PluginError``
        naming the plugin when an entry is neither a name nor a pair."""
        specs = (self.requires,) if isinstance(self.requires, str) else self.requires
        try:
            return [Requirement.parse(spec) for spec in specs]
        except TypeError as exc:
            raise PluginError(f"plugin {self.name!r}: {exc}") from None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name} {self.version or '-'}>"


@dataclass
class PluginInfo:
    """One installed entry point of ``sinewy.plugins``: the plugin, or why it did not load."""

    name: str
    distribution: str
    version: str
    plugin: Plugin | None = None
    error: PluginLoadError | None = None


@functools.cache
def _installed_version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return ""


def installed_entry_points() -> dict[str, EntryPoint]:
    """The installed ``sinewy.plugins`` entry points by name (none of them imported)."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def load_entry_point(ep: EntryPoint) -> Plugin:
    """Import the plugin behind ``ep`` and instantiate it; ``PluginLoadError`` when that fails."""
    distribution = ep.dist.name if ep.dist else "an unknown distribution"
    try:
        obj = ep.load()
        plugin = obj() if isinstance(obj, type) else obj
    except Exception as exc:
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution} failed to load "
            f"({ep.value}): {_one_line(exc)}",
            plugin=ep.name,
            distribution=distribution,
            reason=_one_line(exc),
        ) from exc
    if not isinstance(plugin, Plugin):
        reason = (
            f"entry point {ep.value} gives {type(plugin).__name__}, "
            f"expected a sinewy.core.plugin.Plugin subclass"
        )
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution}: {reason}",
            plugin=ep.name,
            distribution=distribution,
            reason=reason,
        )
    plugin.name = ep.name
    if ep.dist and not plugin.distribution:
        plugin.distribution = ep.dist.name
    try:
        plugin.requirements  # noqa: B018 (well-formed ``requires``)
    except PluginError as exc:
        reason = str(exc).removeprefix(f"plugin {ep.name!r}: ")
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution}: {reason}",
            plugin=ep.name,
            distribution=distribution,
            reason=reason,
        ) from None
    return plugin


def discover() -> list[PluginInfo]:
    """Every installed ``sinewy.plugins`` entry point, loaded, sorted by name; failures are kept
    (``info.error``) rather than raised."""
    infos = []
    for name, ep in sorted(installed_entry_points().items()):
        dist, version = (ep.dist.name, ep.dist.version) if ep.dist else ("?", "?")
        info = PluginInfo(name, dist, version)
        try:
            info.plugin = load_entry_point(ep)
        except PluginLoadError as exc:
            info.error = exc
        infos.append(info)
    return infos


def order_plugins(plugins: Sequence[Plugin]) -> list[Plugin]:
    """``plugins`` in requirement order (each after what it requires; otherwise as given).

    ``MissingPluginError`` names a missing requirement and how to get it; ``PluginCycleError``
    spells out a cycle.
    """
    by_name = {plugin.name: plugin for plugin in plugins}
    done: set[str] = set()
    ordered: list[Plugin] = []

    def visit(plugin: Plugin, path: list[str]) -> None:
        if plugin.name in done:
            return
        if plugin.name in path:
            cycle = [*path[path.index(plugin.name) :], plugin.name]
            raise PluginCycleError(f"plugin requirements form a cycle: {' -> '.join(cycle)}")
        for requirement in plugin.requirements:
            if requirement.name not in by_name:
                raise _missing(plugin, requirement)
            visit(by_name[requirement.name], [*path, plugin.name])
        done.add(plugin.name)
        ordered.append(plugin)

    for plugin in plugins:
        visit(plugin, [])
    return ordered


def _missing(plugin: Plugin, requirement: Requirement) -> MissingPluginError:
    ep = installed_entry_points().get(requirement.name)
    if ep is not None and ep.dist is not None:
        how = (
            f"is installed ({ep.dist.name} {ep.dist.version}) but not added to the App: add it, "
            f"or use DefaultPlugins / App(discover=True)"
        )
    else:
        how = f"is not installed: pip install {requirement.distribution}"
    return MissingPluginError(
        f"plugin {plugin.name!r} requires plugin {requirement.name!r}, which {how}",
        plugin=plugin.name,
        requirement=requirement,
    )


def plugin_manager() -> pluggy.PluginManager:
    """A pluggy manager with the sinewy hookspecs and no plugins (each App has one)."""
    manager = pluggy.PluginManager(PROJECT)
    manager.add_hookspecs(hookspecs)
    return manager


def register(manager: pluggy.PluginManager, plugins: Sequence[Plugin]) -> None:
    """Make ``plugins`` the plugins of ``manager``, registered so that a hook call runs them in
    the order of ``plugins``; ``PluginLoadError`` naming a plugin whose hooks do not fit the
    specs (the manager then holds the plugins before it)."""
    for plugin in manager.get_plugins():
        manager.unregister(plugin)
    for plugin in reversed(plugins):  # pluggy calls the last registered first
        try:
            manager.register(plugin, name=plugin.name)
        except pluggy.PluginValidationError as exc:
            raise PluginLoadError.invalid(plugin, exc) from exc


def call_hook(manager: pluggy.PluginManager, hook: str, **kwargs: Any) -> Any:
    """``manager.hook.<hook>(**kwargs)``; an exception raised by an implementation is raised as
    a ``PluginLoadError`` naming its plugin (found in the traceback) and the hook."""
    caller = getattr(manager.hook, hook)
    try:
        return caller(**kwargs)
    except Exception as exc:
        plugin = raised_by(caller, exc)
        if plugin is None:
            raise
        raise PluginLoadError.in_hook(plugin, hook, exc) from exc


def raised_by(caller: pluggy.HookCaller, exc: BaseException) -> Plugin | None:
    """The plugin whose implementation of ``caller``'s hook raised ``exc``: the outermost frame
    of the traceback that runs one of the implementations, on that plugin."""
    impls = [
        (getattr(impl.function, "__func__", impl.function).__code__, impl.plugin)
        for impl in caller.get_hookimpls()
    ]
    traceback = exc.__traceback__
    while traceback is not None:
        frame = traceback.tb_frame
        for code, plugin in impls:
            if frame.f_code is code and frame.f_locals.get("self", plugin) is plugin:
                return plugin
        traceback = traceback.tb_next
    return None


def hook_impls(
    manager: pluggy.PluginManager, hook: str, plugins: Iterable[Plugin]
) -> Iterator[tuple[Plugin, Any]]:
    """``(plugin, bound implementation)`` of ``hook`` for each of ``plugins`` that has one, in
    the order of ``plugins``: to call them one by one, knowing which plugin a failure is from."""
    impls = {id(impl.plugin): impl.function for impl in getattr(manager.hook, hook).get_hookimpls()}
    for plugin in plugins:
        if id(plugin) in impls:
            yield plugin, impls[id(plugin)]


class AppPlugins:
    """An App's plugins by name and its one pluggy manager, which holds them registered so that a
    hook call runs them in the order of ``plugins`` (as added; requirement order once
    ``order()`` ran)."""

    def __init__(self) -> None:
        self.manager = plugin_manager()
        self._by_name: dict[str, Plugin] = {}
        self._ordered: list[Plugin] = []

    @property
    def plugins(self) -> list[Plugin]:
        """The plugins, in requirement order once ordered (else as added)."""
        return list(self._ordered or self._by_name.values())

    def get(self, name: str) -> Plugin:
        """The plugin called ``name``; ``KeyError`` listing the names there."""
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"App has no plugin {name!r}; it has {list(self._by_name)}") from None

    def add(self, plugin: Plugin | type[Plugin], *, replace: bool) -> None:
        """Add ``plugin`` (a class is instantiated). One of the same name is replaced when
        ``replace`` and their classes are related (one is the other's class or a subclass of
        it), kept when not ``replace``; an unrelated class is a ``PluginError``. Hooks that fit
        no spec are a ``PluginLoadError`` (and the plugin is not added)."""
        if isinstance(plugin, type) and issubclass(plugin, Plugin):
            plugin = plugin()
        if not isinstance(plugin, Plugin):
            raise TypeError(f"App.add_plugin: expected a Plugin or PluginGroup, got {plugin!r}")
        present = self._by_name.get(plugin.name)
        if present is not None:
            if not (isinstance(plugin, type(present)) or isinstance(present, type(plugin))):
                raise PluginError(
                    f"two plugins are named {plugin.name!r}: {present!r} from "
                    f"{present.distribution or '?'} and {plugin!r} from "
                    f"{plugin.distribution or '?'}"
                )
            if not replace:
                return
        previous = dict(self._by_name)
        self._by_name[plugin.name] = plugin
        try:
            register(self.manager, list(self._by_name.values()))
        except PluginLoadError:
            self._by_name = previous
            register(self.manager, list(previous.values()))
            raise

    def order(self) -> list[Plugin]:
        """Put the plugins in requirement order (``order_plugins``), for the manager too."""
        ordered = order_plugins(list(self._by_name.values()))
        register(self.manager, ordered)
        self._ordered = ordered
        return ordered


BuildFn: TypeAlias = "Callable[[App], None]"
"""A bare build function ``fn(app)`` given to ``app.add_plugin``."""


class FunctionPlugin(Plugin):
    """A bare function ``fn(app)`` added as a plugin (``app.add_plugin(fn)``): its build. It is
    named after the function (``module.qualname``), so adding the same function twice keeps
    one."""

    def __init__(self, build: BuildFn) -> None:
        check_system("App.add_plugin", build)
        self.build = build
        self.name = f"{build.__module__}.{getattr(build, '__qualname__', repr(build))}"

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        self.build(app)

    def __repr__(self) -> str:
        return f"<FunctionPlugin {self.name}>"


class PluginGroup:
    """A set of plugins added together: ``app.add_plugin(DefaultPlugins())``."""

    def plugins(self) -> list[Plugin]:
        """The plugins of the set, freshly made."""
        raise NotImplementedError


class DefaultPlugins(PluginGroup):
    """Every installed plugin (entry points of ``sinewy.plugins``); the first that fails to load
    raises its ``PluginLoadError``."""

    def plugins(self) -> list[Plugin]:
        loaded = []
        for info in discover():
            if info.error is not None:
                raise info.error
            assert info.plugin is not None
            loaded.append(info.plugin)
        return loaded


class MinimalPlugins(PluginGroup):
    """Only the core plugin."""

    def plugins(self) -> list[Plugin]:
        return [CorePlugin()]


class CorePlugin(Plugin):
    """The ``core`` plugin: ``sinewy run --fixed-dt SECONDS`` and ``--stats`` (a summary of the run
    printed at shutdown: frames, fixed steps, wall time, frames per wall second)."""

    name = "core"
    distribution = "sinewy-core"

    def __init__(self) -> None:
        self.stats = False
        self._started = 0.0

    @hookimpl
    def sinewy_run_options(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--fixed-dt", type=_positive_float, metavar="SECONDS",
            help="fixed update step (default 1/60 s)",
        )
        parser.add_argument(
            "--stats", action="store_true", help="print frames, steps and wall time at exit"
        )

    @hookimpl
    def sinewy_configure(self, app: App, options: argparse.Namespace) -> None:
        if options.fixed_dt is not None:
            app.time.fixed_dt = options.fixed_dt
        self.stats = options.stats

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        self._started = time.perf_counter()

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        if self.stats:
            wall = time.perf_counter() - self._started
            rate = app.time.frame / wall if wall > 0 else 0.0
            print(
                f"sinewy: {app.time.frame} frames, {app.time.step} fixed steps of "
                f"{app.time.fixed_dt:.6g} s, {app.time.elapsed:.3f} s game time, "
                f"{wall:.3f} s wall, {rate:.1f} frames/s"
            )


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}")
    return value
