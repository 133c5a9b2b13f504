"""Plugins: the ``Plugin`` base class and the ``hookimpl`` marker, the plugin errors, the plugin
sets and ``CorePlugin`` (the ``core`` entry point). Discovery of installed plugins is
``sinewy.core.discovery``; an App's plugins in requirement order, its pluggy manager and hook
calls are ``sinewy.core.registry``.

This module is the one import home of ``Plugin``, ``hookimpl``, the sets (``DefaultPlugins``,
``MinimalPlugins``) and the errors::

    from sinewy.core.plugin import Plugin, hookimpl

A plugin is a ``Plugin`` subclass whose hook implementations are methods marked ``@hookimpl``
(see ``sinewy.core.hookspecs``). It declares its ``name``, the pip ``distribution`` that provides
it (its ``version`` is read from that distribution's metadata) and the plugins it ``requires``.
Installed plugins are found through the entry-point group ``sinewy.plugins``; the entry-point
name is the plugin's name.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable
from importlib import metadata
from typing import TYPE_CHECKING, Any, NamedTuple, TypeAlias

import pluggy
from sinewy.core.errors import SinewyError
from sinewy.core.hookspecs import PROJECT
from sinewy.core.schedule import check_system

if TYPE_CHECKING:
    from sinewy.core.app import App

hookimpl = pluggy.HookimplMarker(PROJECT)
"""Marks a ``Plugin`` method as the implementation of the ``sinewy_*`` hook of its name."""


class PluginError(SinewyError):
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


@functools.cache
def _installed_version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return ""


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
        from sinewy.core.discovery import discover  # (discovery loads Plugin subclasses)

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
