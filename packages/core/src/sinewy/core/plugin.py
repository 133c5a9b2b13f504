"""Plugins: the ``Plugin`` base class, entry-point discovery, requirement order, plugin sets, and
``CorePlugin`` (the ``core`` entry point).

A plugin is a ``Plugin`` subclass whose hook implementations are methods marked ``@hookimpl``
(see ``sinewy.core.hookspecs``). It declares its ``name``, ``version``, the plugins it
``requires`` and the pip ``distribution`` that provides it. Installed plugins are found through
the entry-point group ``sinewy.plugins``; the entry-point name is the plugin's name.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import TYPE_CHECKING, Any, NamedTuple

import pluggy
from sinewy.core import __version__, hookspecs
from sinewy.core.hookspecs import PROJECT, hookimpl

if TYPE_CHECKING:
    from sinewy.core.app import App

GROUP = "sinewy.plugins"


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

    Class attributes: ``name`` (defaults to the class name, lower case, without ``Plugin``),
    ``version`` and ``distribution`` (filled from the package metadata when discovered through an
    entry point and left empty), ``requires`` (plugin names, or ``(name, distribution)`` pairs
    where the distribution is not ``sinewy-<name>``) and ``needs_window`` (True for plugins that
    cannot run without a window; ``HeadlessPlugins`` leaves them out).
    """

    name: str = ""
    version: str = ""
    distribution: str = ""
    requires: tuple[str | tuple[str, str], ...] = ()
    needs_window: bool = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" not in cls.__dict__:
            cls.name = cls.__name__.removesuffix("Plugin").lower() or cls.__name__.lower()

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


def _installed() -> dict[str, EntryPoint]:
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
            f"expected a sinewy.core.app.Plugin subclass"
        )
        raise PluginLoadError(
            f"plugin {ep.name!r} from {distribution}: {reason}",
            plugin=ep.name,
            distribution=distribution,
            reason=reason,
        )
    plugin.name = ep.name
    if ep.dist:
        plugin.distribution = plugin.distribution or ep.dist.name
        plugin.version = plugin.version or ep.dist.version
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
    make_plugin_manager([plugin])  # its hook signatures fit the specs
    return plugin


def discover() -> list[PluginInfo]:
    """Every installed ``sinewy.plugins`` entry point, loaded, sorted by name; failures are kept
    (``info.error``) rather than raised."""
    infos = []
    for name, ep in sorted(_installed().items()):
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
    ep = _installed().get(requirement.name)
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


def make_plugin_manager(plugins: Sequence[Plugin]) -> pluggy.PluginManager:
    """A pluggy manager with the sinewy hookspecs and ``plugins``, whose hook calls run the
    implementations in the order of ``plugins``."""
    manager = pluggy.PluginManager(PROJECT)
    manager.add_hookspecs(hookspecs)
    for plugin in reversed(plugins):  # pluggy calls the last registered first
        try:
            manager.register(plugin, name=plugin.name)
        except pluggy.PluginValidationError as exc:
            raise PluginLoadError.invalid(plugin, exc) from exc
    return manager


def hook_impls(
    manager: pluggy.PluginManager, hook: str, plugins: Iterable[Plugin]
) -> Iterator[tuple[Plugin, Any]]:
    """``(plugin, bound implementation)`` of ``hook`` for each of ``plugins`` that has one, in
    the order of ``plugins``: to call them one by one, knowing which plugin a failure is from."""
    impls = {id(impl.plugin): impl.function for impl in getattr(manager.hook, hook).get_hookimpls()}
    for plugin in plugins:
        if id(plugin) in impls:
            yield plugin, impls[id(plugin)]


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


class HeadlessPlugins(DefaultPlugins):
    """Every installed plugin that can run without a window (``needs_window`` False)."""

    def plugins(self) -> list[Plugin]:
        return [plugin for plugin in super().plugins() if not plugin.needs_window]


class MinimalPlugins(PluginGroup):
    """Only the core plugin."""

    def plugins(self) -> list[Plugin]:
        return [CorePlugin()]


class CorePlugin(Plugin):
    """The ``core`` plugin: ``sinewy run --fixed-dt SECONDS`` and ``--stats`` (a summary of the run
    printed at shutdown: frames, fixed steps, wall time, frames per wall second)."""

    name = "core"
    version = __version__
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
