"""An App's plugins: requirement order, the one pluggy manager that holds them registered in
that order, and hook calls that pin a failure on its plugin (``call_hook``; build, startup and
shutdown are called plugin by plugin through ``hook_impls``)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import pluggy
from sinewy.core import hookspecs
from sinewy.core.discovery import installed_entry_points
from sinewy.core.hookspecs import PROJECT
from sinewy.core.plugin import (
    MissingPluginError,
    Plugin,
    PluginCycleError,
    PluginError,
    PluginLoadError,
    Requirement,
)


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
